"""Dynamic resolution: the internal render size that holds a target frame rate (no GL here).

While the view changes the viewer renders at a fraction of the window's size, chosen each
frame from a model of the render time fitted to the last frames, t = a + b·pixels (a: the
per-frame and per-vertex work, which resolution does not change; b: the per-pixel work). It
picks the largest scale whose predicted time fits the frame budget 1/fps; when none fits
(a geometry-bound scene: a alone exceeds the budget) it takes the largest scale that is not
more than 15 % slower than the smallest, instead of giving up resolution for no speed. When
the view is still it renders once at full size.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["DynamicResolution", "SCALES"]

#: Internal scales (fraction of the window's width and height) the viewer renders at.
SCALES = (1.0, 0.875, 0.75, 0.625, 0.5, 0.375, 0.25)
_HISTORY = 24  # frames in the fit
_HEADROOM = 0.9  # of the budget, left for the display pass and the HUD
_UPGRADE = 0.85  # a larger scale is taken when it is predicted within this of the budget
_FUTILE = 1.15  # geometry-bound: accept this much over the smallest scale's time


class DynamicResolution:
    """Chooses the render size for each frame from measured render times.

    Parameters
    ----------
    full_size : (int, int)
        Window size in pixels (the full resolution).
    fps : float
        Target frames per second while the view changes.
    """

    def __init__(self, full_size: tuple[int, int], fps: float = 30.0):
        self.full_size = (int(full_size[0]), int(full_size[1]))
        self.budget = _HEADROOM / float(fps)
        self.level = 0  # index into SCALES
        self._samples: deque[tuple[float, float]] = deque(maxlen=_HISTORY)

    def size_at(self, level: int) -> tuple[int, int]:
        s = SCALES[level]
        w, h = self.full_size
        return max(1, round(w * s)), max(1, round(h * s))

    @property
    def scale(self) -> float:
        return SCALES[self.level]

    def model(self) -> tuple[float, float] | None:
        """(a seconds, b seconds per pixel) fitted to the recent frames, or None."""
        if not self._samples:
            return None
        p = np.array([s[0] for s in self._samples])
        t = np.array([s[1] for s in self._samples])
        if np.ptp(p) < 0.05 * p.mean():  # one size only: assume it is all per-pixel work
            return 0.0, float(np.median(t) / p.mean())
        b, a = np.polyfit(p, t, 1)
        b = max(float(b), 0.0)
        a = max(float(np.median(t - b * p)), 0.0)
        return a, b

    def record(self, size: tuple[int, int], seconds: float) -> None:
        """Note that a frame of ``size`` took ``seconds`` to render."""
        pixels = float(size[0] * size[1])
        model = self.model()
        if model is not None and len(self._samples) >= 4:
            predicted = model[0] + model[1] * pixels
            if seconds > 4.0 * predicted + 0.05:  # a shader compile or a stall: not the scene
                return
        self._samples.append((pixels, float(seconds)))

    def choose(self, changing: bool) -> tuple[int, int]:
        """The size to render the next frame at (full when the view is still)."""
        if not changing:
            return self.full_size
        model = self.model()
        if model is None:
            return self.size_at(self.level)
        a, b = model
        times = [a + b * self.size_at(i)[0] * self.size_at(i)[1] for i in range(len(SCALES))]
        fitting = [i for i, t in enumerate(times) if t <= self.budget]
        if fitting:
            best = fitting[0]
            if best < self.level and times[best] > _UPGRADE * self.budget:
                best = self.level if self.level in fitting else best  # no flicker up and down
        else:
            floor = times[-1] * _FUTILE
            best = next(i for i, t in enumerate(times) if t <= floor)
        # at most two steps per frame, so that one odd frame does not swing the size
        self.level = int(np.clip(best, self.level - 2, self.level + 2))
        return self.size_at(self.level)
