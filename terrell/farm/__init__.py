"""Frame farming: an animation's frames (or a sweep's stills) rendered by several workers.

- :mod:`terrell.farm.work`: what a worker does (runs of frames, the retarded-time history
  replayed so every frame is bit-identical to a one-process render, frames encoded);
- :mod:`terrell.farm.local`: worker processes on this machine (``spawn``);
- :mod:`terrell.farm.ray_cluster`: Ray actors on a cluster (the ``cluster`` extra);
- :mod:`terrell.farm.schedule`: runs handed to workers in order, dead workers restarted;
- :mod:`terrell.farm.output`: frames written in order, no partial file left at the output;
- :mod:`terrell.farm.sweep`: ``--set KEY=VALUES`` parameter sweeps;
- :mod:`terrell.farm.devices`: the EGL devices and which one a worker renders on.

See docs/farm.md.
"""

from __future__ import annotations

from .api import open_pool, render_animation
from .schedule import FarmError
from .sweep import Sweep, parse_assignments, render_sweep

__all__ = [
    "render_animation",
    "render_sweep",
    "open_pool",
    "parse_assignments",
    "Sweep",
    "FarmError",
]
