"""Handing runs of frames to workers, and what happens when a worker dies.

:class:`Farm` drives a pool of workers (:class:`~terrell.farm.local.LocalPool` or
:class:`~terrell.farm.ray_cluster.RayPool`; both speak the messages of
:func:`terrell.farm.local.worker_main`). Runs are handed out in frame order to whichever
worker is free, but never more than ``ahead`` frames past the first frame not yet received,
so the frames the parent holds back for in-order writing stay few.

A worker that dies is restarted and the frames of its run that had not arrived are handed
out again as a new run (its history is replayed, so they are the same frames); frames that
arrived are never rendered or written again. A frame during which workers died twice, a
worker that cannot start, and a frame that raises an error each end the farm with one
:class:`FarmError` naming the frame and the worker.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import TerrellError
from .work import Run

__all__ = ["Farm", "FarmError", "MAX_DEATHS_PER_FRAME"]

#: Worker deaths while rendering one frame before the farm gives up on it.
MAX_DEATHS_PER_FRAME = 2
#: Times a worker may die before it has started before the farm gives up.
MAX_START_FAILURES = 2


class FarmError(TerrellError):
    """A frame or a worker failed; the message names which."""


@dataclass
class _Assignment:
    run: Run
    next: int  # first frame not yet received


class Farm:
    """Renders runs on a pool of workers.

    Parameters
    ----------
    pool
        ``size``, ``labels``, ``start(slot)``, ``send(slot, message)``,
        ``events(timeout) -> [(slot, message)]``, ``close()``.
    scenes : dict
        Scene id -> Scene, sent to a worker before its first run of that scene.
    describe : callable, optional
        ``describe(run, index)``: how to name frame ``index`` in messages (default
        ``"frame N"``).
    """

    def __init__(self, pool, scenes: dict, describe: Callable[[Run, int], str] | None = None):
        self.pool = pool
        self.scenes = scenes
        self.describe = describe or (lambda run, i: f"frame {i}")
        self.restarts = 0
        self._has_scene: list[set[int]] = [set() for _ in range(pool.size)]
        self._busy: list[_Assignment | None] = [None] * pool.size
        self._deaths: dict[tuple[int, int], int] = {}
        self._start_failures = 0
        self._next_run_id = 0

    def _new_id(self) -> int:
        self._next_run_id += 1
        return self._next_run_id

    def run(
        self,
        runs: list[Run],
        deliver: Callable[[Run, int, object, object, tuple[int, int]], None],
        ahead: int | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> bool:
        """Render ``runs``; ``deliver(run, index, payload, stats, size)`` for each frame as it
        arrives. Returns False when ``stop()`` became true first (the runs in flight are
        abandoned; what was delivered stays delivered).

        Raises
        ------
        FarmError
        """
        self._next_run_id = max([self._next_run_id, *(r.run_id for r in runs)])
        pending: deque[Run] = deque(sorted(runs, key=lambda r: (r.scene_id, r.first)))
        remaining = sum(len(r) for r in runs)
        while remaining:
            if stop is not None and stop():
                return False
            self._dispatch(pending, ahead)
            for slot, message in self.pool.events(timeout=0.25):
                kind = message[0]
                work = self._busy[slot]
                if kind == "frame":
                    _, run_id, index, payload, stats, size = message
                    if work is None or work.run.run_id != run_id or index != work.next:
                        continue  # a stale message from an abandoned run
                    work.next = index + 1
                    remaining -= 1
                    deliver(work.run, index, payload, stats, size)
                elif kind == "done":
                    if work is not None and work.run.run_id == message[1]:
                        self._busy[slot] = None
                elif kind == "error":
                    _, run_id, index, detail = message
                    run = work.run if work is not None else None
                    what = self.describe(run, index) if run is not None else f"frame {index}"
                    raise FarmError(f"{what} failed on {self.pool.labels[slot]}: {detail}")
                elif kind == "setup-error":
                    raise FarmError(f"cannot start {message[1]}")
                elif kind == "ready":
                    self.pool.labels[slot] = message[1].label
                    self.pool.info[slot] = message[1]
                elif kind == "died":
                    self._died(slot, message[1], pending)
        return True

    def wait_ready(self) -> None:
        """Wait until every worker has started (its context and renderer made).

        Raises
        ------
        FarmError
            For a worker that cannot start.
        """
        while any(info is None for info in self.pool.info):
            for slot, message in self.pool.events(timeout=0.25):
                if message[0] == "ready":
                    self.pool.labels[slot] = message[1].label
                    self.pool.info[slot] = message[1]
                elif message[0] == "setup-error":
                    raise FarmError(f"cannot start {message[1]}")
                elif message[0] == "died":
                    self._died(slot, message[1], deque())

    def _dispatch(self, pending: deque[Run], ahead: int | None) -> None:
        if not pending:
            return
        lowest = min([pending[0].first] + [w.next for w in self._busy if w is not None])
        for slot in range(self.pool.size):
            if not pending:
                return
            if self._busy[slot] is not None or not self.pool.alive(slot):
                continue
            run = pending[0]
            if ahead is not None and run.first >= lowest + ahead:
                return
            pending.popleft()
            if run.scene_id not in self._has_scene[slot]:
                self.pool.send(slot, ("scene", run.scene_id, self.scenes[run.scene_id]))
                self._has_scene[slot].add(run.scene_id)
            self.pool.send(slot, ("run", run))
            self._busy[slot] = _Assignment(run, run.first)

    def _died(self, slot: int, reason: str, pending: deque[Run]) -> None:
        label = self.pool.labels[slot]
        work = self._busy[slot]
        self._busy[slot] = None
        self._has_scene[slot] = set()
        if self.pool.info[slot] is None:  # before it said it was ready
            self._start_failures += 1
            if self._start_failures >= MAX_START_FAILURES:
                raise FarmError(
                    f"{label} died while starting ({reason}); a Python script that starts "
                    "workers must do so under if __name__ == '__main__': (they are spawned)"
                )
        elif work is not None and work.next < work.run.stop:
            key = (work.run.scene_id, work.next)
            self._deaths[key] = self._deaths.get(key, 0) + 1
            if self._deaths[key] >= MAX_DEATHS_PER_FRAME:
                raise FarmError(
                    f"{self.describe(work.run, work.next)}: workers died rendering it "
                    f"{self._deaths[key]} times, last {label} ({reason})"
                )
        if work is not None and work.next < work.run.stop:
            pending.appendleft(work.run.rest(work.next, self._new_id()))
        self.restarts += 1
        self.pool.start(slot)
