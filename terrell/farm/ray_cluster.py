"""Workers as Ray actors (the ``cluster`` extra: ``pip install 'terrell[cluster]'``).

:class:`RayPool` joins a Ray cluster (``address``; ``"auto"`` or None: a running one, else it
starts a local one and shuts it down at the end) and starts one actor per worker, each
holding its own EGL context and :class:`~terrell.rasterizer.Renderer`. On a cluster with
GPUs each actor asks for ``num_gpus=1`` and renders on its GPU: Ray tells it its CUDA device
(``ray.get_gpu_ids()``) and :func:`terrell.farm.devices.device_for_cuda` finds the EGL device
with that ``EGL_CUDA_DEVICE_NV``, set as ``GLCONTEXT_DEVICE_INDEX`` before the context is
made (EGL ignores ``CUDA_VISIBLE_DEVICES``). Without GPUs each actor asks for one CPU and
gives llvmpipe its share of the cluster's cores (``LP_NUM_THREADS``).

Scenes travel through Ray's object store: the parent puts each loaded scene (meshes
included, as arrays) once, and each actor fetches it once; the workers read no scene or mesh
files, so the nodes need no shared file system, only terrell installed. An actor returns a
whole run of frames at once (encoded: display pixels for a video, PNG bytes for a folder);
an actor that dies loses only its run in flight, which is handed out again.

The pool speaks the messages of :func:`terrell.farm.local.worker_main` to
:class:`terrell.farm.schedule.Farm`.
"""

from __future__ import annotations

import logging
import os
import socket
import traceback

from ..errors import TerrellError
from .work import RunRenderer, WorkerInfo

__all__ = ["RayPool", "RayWorker"]


def _ray():
    try:
        import ray
    except ImportError:
        raise TerrellError(
            "--ray needs Ray: pip install 'terrell[cluster]' (or render with --workers N)"
        ) from None
    return ray


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


class RayWorker:
    """The body of one Ray actor: a renderer on this actor's GPU (or llvmpipe)."""

    def __init__(self, slot: int, threads: int):
        import ray

        from .devices import device_for_cuda

        self.slot = slot
        self.device_index = None
        gpus = ray.get_gpu_ids()
        self.gpu = None
        if gpus:
            self.gpu = int(gpus[0])
            self.device_index = device_for_cuda(self.gpu)
            if self.device_index is not None:
                os.environ["GLCONTEXT_DEVICE_INDEX"] = str(self.device_index)
        elif "LP_NUM_THREADS" not in os.environ:
            os.environ["LP_NUM_THREADS"] = str(max(1, threads))
        gpu = f", GPU {self.gpu}" if self.gpu is not None else ""
        self.label = (
            f"worker {slot + 1} (Ray actor pid {os.getpid()} on {socket.gethostname()}{gpu})"
        )
        self.error = None
        self.scenes: dict[int, object] = {}
        try:
            from ..rasterizer import Renderer

            self.renderer = Renderer()
            self.runs = RunRenderer(self.renderer, self.label)
        except Exception as exc:
            self.error = f"{self.label}: {_one_line(exc)}"

    def info(self):
        if self.error is not None:
            return ("setup-error", self.error)
        info = self.renderer.info()
        return (
            "ready",
            WorkerInfo(
                label=self.label,
                pid=os.getpid(),
                node=socket.gethostname(),
                gl_renderer=str(info.get("GL_RENDERER", "")),
                device_index=self.device_index,
                extra={"cuda_device": self.gpu},
            ),
        )

    def render_run(self, scene_id: int, scene_ref: list, run) -> list[tuple]:
        """The messages for ``run``: a ``frame`` per frame then ``done``, or ``error``."""
        import ray

        from ..errors import TerrellError as _Error

        if scene_id not in self.scenes:
            self.scenes = {scene_id: ray.get(scene_ref[0])}  # one scene kept at a time
        out: list[tuple] = []
        index = run.first
        try:
            for index, payload, stats, size in self.runs.render(self.scenes[scene_id], run):
                out.append(("frame", run.run_id, index, payload, stats, size))
        except Exception as exc:
            detail = _one_line(exc)
            if not isinstance(exc, _Error):
                where = traceback.extract_tb(exc.__traceback__)[-1]
                detail = f"{type(exc).__name__}: {detail} (at {where.filename}:{where.lineno})"
            return [*out, ("error", run.run_id, index, detail)]
        return [*out, ("done", run.run_id)]


class RayPool:
    """Ray actors as workers.

    Parameters
    ----------
    workers : int or "auto"
        ``"auto"``: one per GPU of the cluster, else one per two CPUs.
    address : str, optional
        Cluster to join; None or ``"auto"``: a running one (``RAY_ADDRESS`` or the one
        ``ray start`` left on this machine), else a local cluster started here.
    """

    def __init__(self, workers: int | str = "auto", address: str | None = None):
        ray = _ray()
        self._ray = ray
        self._started_here = False
        if not ray.is_initialized():
            options = {"logging_level": logging.WARNING, "log_to_driver": False}
            if address in (None, "auto"):
                try:
                    ray.init(address="auto", **options)
                except ConnectionError:
                    ray.init(include_dashboard=False, **options)
                    self._started_here = True
            else:
                try:
                    ray.init(address=address, **options)
                except ConnectionError as exc:
                    raise TerrellError(f"--ray {address}: {_one_line(exc)}") from None
        resources = ray.cluster_resources()
        gpus = int(resources.get("GPU", 0))
        cpus = int(resources.get("CPU", 1))
        if workers == "auto":
            workers = gpus if gpus else max(1, cpus // 2)
        self.size = int(workers)
        if self.size < 1:
            raise TerrellError(f"workers must be >= 1 or 'auto', got {workers!r}")
        self._threads = max(1, cpus // self.size)
        resources_each = {"num_gpus": 1} if gpus else {"num_cpus": 1}
        self._actor_class = ray.remote(max_restarts=0, **resources_each)(RayWorker)
        self._actors: list = [None] * self.size
        self._pending: dict = {}  # ObjectRef -> (slot, run or None)
        self._scene_refs: dict[int, object] = {}
        self.labels = [f"worker {i + 1} (Ray actor)" for i in range(self.size)]
        self.info: list[WorkerInfo | None] = [None] * self.size
        for slot in range(self.size):
            self.start(slot)

    def start(self, slot: int) -> None:
        if self._actors[slot] is not None:
            self._ray.kill(self._actors[slot])
        actor = self._actor_class.remote(slot, self._threads)
        self._actors[slot] = actor
        self.info[slot] = None
        self._pending[actor.info.remote()] = (slot, None)

    def alive(self, slot: int) -> bool:
        return self._actors[slot] is not None

    def pid(self, slot: int) -> int | None:
        info = self.info[slot]
        return None if info is None else info.pid

    def send(self, slot: int, message) -> None:
        if message[0] == "scene":
            if message[1] not in self._scene_refs:
                self._scene_refs[message[1]] = self._ray.put(message[2])
        elif message[0] == "run":
            run = message[1]
            ref = self._actors[slot].render_run.remote(
                run.scene_id, [self._scene_refs[run.scene_id]], run
            )
            self._pending[ref] = (slot, run)

    def events(self, timeout: float) -> list[tuple]:
        if not self._pending:
            return []
        ready, _ = self._ray.wait(list(self._pending), num_returns=1, timeout=timeout)
        if ready:  # and whatever else is done by now
            ready, _ = self._ray.wait(
                list(self._pending), num_returns=len(self._pending), timeout=0
            )
        out: list[tuple] = []
        for ref in ready:
            entry = self._pending.pop(ref, None)
            if entry is None:
                continue
            slot, run = entry
            try:
                result = self._ray.get(ref)
            except self._ray.exceptions.RayActorError as exc:
                out.append((slot, ("died", _one_line(exc))))
                self._actors[slot] = None
                for other in [r for r, (s, _) in self._pending.items() if s == slot]:
                    del self._pending[other]
                continue
            except self._ray.exceptions.RayError as exc:
                if run is None:
                    out.append((slot, ("setup-error", f"{self.labels[slot]}: {_one_line(exc)}")))
                else:
                    out.append((slot, ("error", run.run_id, run.first, _one_line(exc))))
                continue
            if isinstance(result, tuple):  # info()
                out.append((slot, result))
            else:
                out.extend((slot, message) for message in result)
        return out

    def close(self, force: bool = False) -> None:
        for slot, actor in enumerate(self._actors):
            if actor is not None:
                self._ray.kill(actor)
                self._actors[slot] = None
        self._pending.clear()
        self._scene_refs.clear()
        if self._started_here:
            self._ray.shutdown()
