"""Worker processes on this machine.

Each worker is a process started with ``spawn`` (never ``fork``: an EGL context in a forked
child of a process that has drawn hangs on Mesa, and Python 3.11 forks by default); it makes
its own EGL context and :class:`~terrell.rasterizer.Renderer` and renders the runs it is sent
(:class:`terrell.farm.work.RunRenderer`). Parent and worker talk over one pipe per worker:
the parent sends scenes (pickled, meshes included) and runs, the worker sends each frame as
soon as it is encoded. A worker that dies (killed, crashed) closes its pipe; the parent sees
that at once through the process sentinel and restarts it (:class:`terrell.farm.schedule.Farm`).

Workers ignore SIGINT: Ctrl-C in a terminal reaches the whole process group, and the parent
alone decides to stop.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import traceback
from multiprocessing.connection import wait

from ..errors import TerrellError
from .work import RunRenderer, WorkerInfo

__all__ = ["LocalPool", "worker_main"]


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def worker_main(conn, slot: int, env: dict[str, str]) -> None:
    """A worker process: renders what the parent sends over ``conn`` until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.environ.update(env)
    label = f"worker {slot + 1} (pid {os.getpid()})"
    try:
        from ..rasterizer import Renderer

        renderer = Renderer()
        info = renderer.info()
        conn.send(
            (
                "ready",
                WorkerInfo(
                    label=label,
                    pid=os.getpid(),
                    node=os.uname().nodename,
                    gl_renderer=str(info.get("GL_RENDERER", "")),
                    device_index=int(env["GLCONTEXT_DEVICE_INDEX"])
                    if "GLCONTEXT_DEVICE_INDEX" in env
                    else None,
                ),
            )
        )
    except Exception as exc:
        conn.send(("setup-error", f"{label}: {_one_line(exc)}"))
        return
    runs = RunRenderer(renderer, label)
    scenes: dict[int, object] = {}
    while True:
        try:
            message = conn.recv()
        except EOFError:
            return  # the parent went away
        if message[0] == "stop":
            break
        if message[0] == "scene":
            scenes[message[1]] = message[2]
            continue
        run = message[1]
        index = run.first
        try:
            for index, payload, stats, size in runs.render(scenes[run.scene_id], run):
                conn.send(("frame", run.run_id, index, payload, stats, size))
            conn.send(("done", run.run_id))
        except Exception as exc:
            detail = _one_line(exc)
            if not isinstance(exc, TerrellError):
                where = traceback.extract_tb(exc.__traceback__)[-1]
                detail = f"{type(exc).__name__}: {detail} (at {where.filename}:{where.lineno})"
            conn.send(("error", run.run_id, index, detail))
    renderer.release()


class LocalPool:
    """``workers`` spawned worker processes, one renderer each.

    Parameters
    ----------
    workers : int
    env : list of dict, optional
        Extra environment for each worker (e.g. ``GLCONTEXT_DEVICE_INDEX``).
    """

    def __init__(self, workers: int, env: list[dict[str, str]] | None = None):
        self.size = int(workers)
        self._env = env or [{} for _ in range(self.size)]
        self._context = multiprocessing.get_context("spawn")
        self._processes: list = [None] * self.size
        self._conns: list = [None] * self.size
        self.labels = [f"worker {i + 1}" for i in range(self.size)]
        self.info: list[WorkerInfo | None] = [None] * self.size
        for slot in range(self.size):
            self.start(slot)

    def start(self, slot: int) -> None:
        """Start (or restart) the worker of ``slot``."""
        parent, child = self._context.Pipe(duplex=True)
        process = self._context.Process(
            target=worker_main,
            args=(child, slot, self._env[slot]),
            name=f"terrell-worker-{slot + 1}",
            daemon=True,
        )
        process.start()
        child.close()  # only the worker holds its end: its death closes the pipe
        self._processes[slot], self._conns[slot] = process, parent
        self.labels[slot] = f"worker {slot + 1} (pid {process.pid})"
        self.info[slot] = None

    def pid(self, slot: int) -> int | None:
        p = self._processes[slot]
        return None if p is None else p.pid

    def send(self, slot: int, message) -> None:
        try:
            self._conns[slot].send(message)
        except (BrokenPipeError, ConnectionResetError, OSError):
            pass  # the worker died: its sentinel says so

    def events(self, timeout: float) -> list[tuple]:
        """Messages that arrived, as ``(slot, message)``; ``(slot, ("died", reason))`` for a
        worker that exited (after the messages it sent before)."""
        waitables = {}
        for slot, (p, c) in enumerate(zip(self._processes, self._conns, strict=True)):
            if p is not None:
                waitables[c] = slot
                waitables[p.sentinel] = slot
        out: list[tuple] = []
        dead: set[int] = set()
        for ready in wait(list(waitables), timeout):
            slot = waitables[ready]
            if slot in dead:
                continue
            conn = self._conns[slot]
            try:
                while conn.poll():
                    out.append((slot, conn.recv()))
            except Exception:  # EOF or a message cut off: the worker died sending it
                dead.add(slot)
            if ready is self._processes[slot].sentinel:
                dead.add(slot)
        for slot in dead:
            p = self._processes[slot]
            p.join(timeout=5)
            code = p.exitcode
            reason = (
                f"killed by signal {-code}" if code is not None and code < 0 else f"exit {code}"
            )
            self._conns[slot].close()
            self._processes[slot] = None
            out.append((slot, ("died", reason)))
        return out

    def alive(self, slot: int) -> bool:
        return self._processes[slot] is not None

    def close(self, force: bool = False) -> None:
        """Stop every worker: when idle (``force``: at once, mid-frame)."""
        for slot, p in enumerate(self._processes):
            if p is not None and not force:
                self.send(slot, ("stop",))
        for slot, p in enumerate(self._processes):
            if p is None:
                continue
            p.join(timeout=0 if force else 10)
            if p.is_alive():
                p.kill()
                p.join()
            self._conns[slot].close()
            self._processes[slot] = None
