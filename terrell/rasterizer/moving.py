"""GPU state of moving objects: motion uniforms and tables, retarded-time history, counters.

Each object keeps, between frames, the light-travel delay of every vertex for the last two
frames (the paper's initial guesses 2 and 3 need them), and the world times of those frames.
The objects' histories are regions of one storage buffer and their motion tables regions of
one texel array (pools.py), so that a compute stage reaches every object of a batch.
Rendering the same t̂ again replaces the latest entry instead of shifting; going back in
time or changing the mesh forgets the history.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import moderngl
import numpy as np

from ..errors import RenderError
from ..physics.motion import (
    CircularOrbit,
    ConstantSpin,
    FixedOrientation,
    inverse_gamma_at,
    inverse_gamma_of,
    spin_speed_drift_bound,
    spinning_vertex_speed,
    uncontract,
)
from ..physics.projection import FrameCamera, balls_outside_view
from ..physics.retarded import uniform_delay_window
from ..tolerances import SPIN_CHECK_SLACK
from .frame_guard import ObjectSceneError
from .motion_table import (
    MOTION_KIND,
    SPIN_KIND,
    MotionTable,
    UnresolvedMotion,
    classify_motion,
    fixed_rotation,
)
from .pools import BufferPool, TexelPool
from .programs import mat3_bytes
from .resource_cache import ResourceCache

__all__ = ["MovingObjects", "RetardedStats", "SOLVER_CODE", "GUESS_CODE"]

SOLVER_CODE = {"closed-form": 0, "newton": 1, "fixed-point": 2}
GUESS_CODE = {"current": 0, "previous": 1, "extrapolate": 2}
#: Delays sampled across a uniform motion's window for object view culling.
_CULL_SAMPLES = 33


@dataclass
class RetardedStats:
    """Retarded-time work for one object in one frame (compute stage, mesh vertices)."""

    solver: str
    initial_guess: str
    vertices: int
    mean_iterations: float
    max_iterations: int
    unconverged: int


@dataclass
class _History:
    mesh: object
    owner: MovingObjects
    history_start: int  # its vertices' (last, before last) delays from there (vec2 units)
    times: list[float] = field(default_factory=list)  # most recent first, at most two
    table_start: int | None = None  # MotionTable.data, 3 x samples vec4, in the table pool
    table_length: int = 0
    motion_table: MotionTable | None = None  # this frame's (float64: culling, the next frame)
    uploaded: object = None  # the MotionTable.data in ``table``
    uploaded_base: int | None = None  # its sample row 0 is relative to (None: absolute)
    table_base: int | None = None  # this frame's base sample for the float32 path
    table_of: tuple | None = None  # (motion, spin, radius, (t̂, f)) of ``motion_table``

    def release(self) -> None:
        self.owner.histories.free(self.history_start)
        if self.table_start is not None:
            self.owner.tables.free(self.table_start)


class MovingObjects:
    """Per-object motion state; owned by a Renderer."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        #: the frame's retarded-time counters, four per moving object (begin_frame)
        self.counters = ctx.buffer(reserve=16 * 16)
        #: by scene object (weakly: released once the program drops the object)
        self._states: ResourceCache[_History] = ResourceCache(_History.release)
        #: every object's retarded-time history: a vec2 per vertex (binding 5)
        self.histories = BufferPool(ctx, {"history": 8}, capacity=4096)
        #: every tabulated object's motion table (texture unit TEXEL_UNITS["motion_table"])
        self.tables = TexelPool(ctx, {"motion_table": ("f4", 4)}, "motion tables")
        #: by object: (motion, spin, classify_motion's kinds, spin bounded below c for all t)
        self._kinds: ResourceCache[tuple] = ResourceCache(lambda _: None)

    def skip_frame(self, obj) -> None:
        """``obj`` is not dispatched this frame (culled): its history no longer holds the
        last frames' delays, so the next frame starts from guess 1."""
        state = self._states.get(obj)
        if state is not None:
            state.times.clear()

    def forget_history(self) -> None:
        """Drop every object's retarded-time history (the next frame starts from guess 1)."""
        self._states.clear()

    def release(self) -> None:
        self.forget_history()
        self.counters.release()
        self.histories.release()
        self.tables.release()

    def _state(self, obj, n_vertices: int) -> _History:
        state = self._states.get(obj)
        if state is None or state.mesh is not obj.mesh:
            start = self.histories.allocate(max(1, n_vertices))
            state = self._states.put(obj, _History(obj.mesh, self, start))
        return state

    @staticmethod
    def solver_for(obj, settings) -> str:
        """The solver the GPU uses for ``obj`` under the scene's retarded-time settings."""
        motion_kind, spin_kind = classify_motion(obj)
        requested = getattr(settings, "solver", "auto")
        closed_ok = motion_kind in ("static", "uniform") and spin_kind == "fixed"
        if requested == "auto":
            return "closed-form" if closed_ok else "newton"
        if requested == "closed-form" and not closed_ok:
            raise RenderError(
                f"object {obj.name!r}: the closed-form retarded time needs uniform motion "
                'without spin; use retarded_time.solver = "newton" or "auto"'
            )
        return requested

    def uniforms(
        self,
        obj,
        n_vertices: int,
        radius: float,
        cam: FrameCamera,
        settings,
        advance: bool,
    ) -> dict[str, object]:
        """Uniforms for ``obj`` this frame; binds its history, counters and motion table.

        Parameters
        ----------
        advance : bool
            True for the frame's main pass (the history moves on to this t̂); False for
            extra passes of the same frame.
        """
        motion_kind, spin_kind = self.kinds(obj)
        t_hat = cam.time
        f = np.asarray(cam.position, dtype=np.float64)
        u: dict[str, object] = {
            "u_motion_kind": MOTION_KIND[motion_kind],
            "u_spin_kind": SPIN_KIND[spin_kind],
            "u_rotation": mat3_bytes(fixed_rotation(obj)),
        }
        spin = getattr(obj, "spin", None)
        if spin_kind == "constant":
            u["u_spin_axis"] = tuple(float(c) for c in spin.axis)
            u["u_spin_rate"] = float(spin.rate)
        if motion_kind == "static":
            offset = np.asarray(obj.position, dtype=np.float64) - f
            u.update(
                u_offset=tuple(offset),
                u_origin_now=tuple(offset),
                u_object_velocity=(0.0, 0.0, 0.0),
                u_object_inv_gamma=1.0,
                u_proper_time_now=float(t_hat),  # a clock at rest in the world shows t
            )
            return u
        motion = obj.motion
        if spin_kind == "constant":
            points = self._spin_check_points(obj)
            if not self._spin_always_below_c(obj, points):
                self._check_spin_speed(obj, points, motion, spin, t_hat, self._kind_entry(obj))
        state = self._state(obj, n_vertices)
        if motion_kind == "uniform":
            origin = np.asarray(motion.position(t_hat), dtype=np.float64) - f
            beta = np.asarray(motion.velocity(t_hat), dtype=np.float64)
            u.update(
                u_offset=tuple(origin),
                u_origin_now=tuple(origin),
                u_object_velocity=tuple(beta),
                u_object_inv_gamma=float(inverse_gamma_of(beta)),
                u_proper_time_now=float(motion.proper_time(t_hat)),
            )
            state.motion_table = None
        else:
            try:
                kept = state.table_of
                same = kept is not None and kept[0] is motion and kept[1] is spin
                previous = state.motion_table if same and kept[2] == radius else None
                frame = (float(t_hat), f.tobytes())
                if previous is not None and kept[3] == frame:
                    table = previous  # the same frame again (a paused viewer, a re-render)
                else:
                    table = MotionTable.for_frame(previous, motion, spin, radius, f, t_hat)
            except UnresolvedMotion as exc:
                raise ObjectSceneError(obj, exc.field, str(exc)) from None
            state.motion_table = table
            state.table_of = (motion, spin, radius, frame)  # compared by identity; the frame
            origin = np.asarray(motion.position(t_hat), dtype=np.float64) - f
            u.update(
                u_offset=tuple(origin),
                u_table_samples=table.samples,
                u_table_shift=tuple(float(c) for c in table.shift),
                u_table_start=table.start,
                u_table_step=table.step,
            )
        solver = self.solver_for(obj, settings)
        single = self._float_path(obj, state, u, motion_kind, spin_kind, settings)
        if motion_kind == "tabulated":
            self._upload_table(state, single)
            u["u_table_first"] = state.table_start
        u["u_history_base"] = state.history_start
        # Retarded-time solver and the paper's initial guesses.
        if state.times and t_hat < state.times[0]:
            state.times.clear()  # going back in time: the history means nothing
        same_frame = bool(state.times) and t_hat == state.times[0]
        frames = len(state.times)
        since_last = t_hat - state.times[0] if frames else 0.0
        if frames >= 2 and state.times[0] != state.times[1]:
            extrapolation = since_last / (state.times[0] - state.times[1])
        else:
            extrapolation = 0.0
        u.update(
            u_solver=SOLVER_CODE[solver],
            u_delta=float(getattr(settings, "tolerance", 1e-4)),
            u_max_iterations=int(getattr(settings, "max_iterations", 1000)),
            u_initial_guess=GUESS_CODE[getattr(settings, "initial_guess", "extrapolate")],
            u_history_frames=frames,
            u_history_shift=0 if (same_frame or not advance) else 1,
            u_since_last=float(since_last),
            u_extrapolation=float(extrapolation),
        )
        if advance and not same_frame:
            state.times = [t_hat, *state.times][:2]
        return u

    def _float_path(
        self, obj, state: _History, u: dict, motion_kind: str, spin_kind: str, settings
    ) -> bool:
        """Whether ``obj``'s retarded time runs in float32 (motion.glsl, ``retarded_time.
        precision``); sets the reference uniforms of the float path, or ``u_retarded_double``
        for the float64 one.

        The reference delay d_ref is the origin's retarded delay (uniform motion, closed
        form) or the middle of the frame's delay window (tabulated); r_ref, τ_ref, the spin's
        phase and F_ref = d_ref − |r_ref| are formed here in float64.
        """
        if getattr(settings, "precision", "single") == "double":
            u["u_retarded_double"] = 1
            return False
        spin = getattr(obj, "spin", None)
        rate = float(np.float32(spin.rate)) if spin_kind == "constant" else 0.0
        table = state.motion_table
        if motion_kind == "uniform":
            origin = np.asarray(u["u_origin_now"], dtype=np.float64)
            beta = np.asarray(u["u_object_velocity"], dtype=np.float64)
            inv_gamma = float(u["u_object_inv_gamma"])
            b, c, a = float(beta @ origin), float(origin @ origin), inv_gamma * inv_gamma
            root = math.sqrt(b * b + a * c)
            d_ref = (root - b) / a if b <= 0.0 else c / (b + root)
            r_ref = origin - beta * d_ref
            tau_ref = float(u["u_proper_time_now"]) - d_ref * inv_gamma
            lo, hi = -d_ref, 1e30
        else:
            d_ref = 0.5 * (table.window[0] + table.window[1])
            lo, hi = table.start - d_ref, table.start + table.step * (table.samples - 1) - d_ref
            at = (d_ref - table.start) / table.step
            index = int(min(max(math.floor(at), 0), table.samples - 2))
            ref = _hermite_row0(table, index, at - index)  # MotionTable.state_at at d_ref
            ref[:3] += table.shift
            r_ref, tau_ref = ref[:3], float(ref[3])
            base = state.uploaded_base
            if state.uploaded is not table.data or base is None:
                base = int(min(max(round(at), 0), table.samples - 1))
            state.table_base = base
            offset = table.data[0, base] - ref
            offset[:3] += table.shift
            u.update(
                u_ref_index=index,
                u_ref_fraction=float(at - index),
                u_table_offset=tuple(offset.tolist()),
            )
        r_len = math.sqrt(float(r_ref @ r_ref))
        phase = (rate * tau_ref) % (2.0 * math.pi)
        u.update(
            u_ref_delay=float(d_ref),
            u_ref_origin=tuple(r_ref.tolist()),
            u_ref_length=r_len,
            u_ref_residual=float(d_ref - r_len),
            u_ref_proper_time=float(tau_ref),
            u_ref_spin_phase=float(phase),
            u_ref_window=(float(lo), float(hi)),
        )
        return True

    def _upload_table(self, state: _History, single: bool) -> None:
        """Upload this frame's motion table where the GPU does not hold it: as it is for the
        float64 path, row 0 less its sample ``state.table_base`` for the float32 one."""
        table = state.motion_table
        base = state.table_base if single else None
        if state.uploaded is table.data and state.uploaded_base == base:
            return  # a reused table is on the GPU
        data = np.array(table.data, dtype=np.float64)
        if base is not None:
            data[0] -= table.data[0, base]
        data = data.reshape(-1, 4)
        if state.table_start is None or state.table_length != len(data):
            if state.table_start is not None:
                self.tables.free(state.table_start)
            state.table_start, state.table_length = self.tables.allocate(len(data)), len(data)
        self.tables.write("motion_table", state.table_start, data)
        state.uploaded = table.data
        state.uploaded_base = base

    @staticmethod
    def _spin_check_points(obj) -> np.ndarray:
        """The vertices at which ``obj``'s constant spin can move it fastest (the mesh keeps
        them per spin axis: :meth:`Mesh.spin_points`)."""
        spin = obj.spin
        return obj.mesh.spin_points(np.asarray(spin.initial).T @ np.asarray(spin.axis))

    @staticmethod
    def _check_spin_speed(obj, points: np.ndarray, motion, spin, t_hat: float, entry) -> None:
        """Refuse a spin that moves vertices faster than light (eq 13 would be meaningless).

        The exact speed is found again only once t̂ is so far from the last check that the
        speed could have reached 1 since (:func:`spin_speed_drift_bound`; ``entry[4]``: the
        last check's t̂ and speed)."""
        last, drift = entry[4], entry[3][2]
        if last is not None and drift is not None:
            t0, s0 = last
            if abs(t_hat - t0) * drift < SPIN_CHECK_SLACK * (1.0 - s0):
                return
        speed = spinning_vertex_speed(points, motion, spin, t_hat)
        entry[4] = (t_hat, speed) if speed < 1.0 else None
        if not speed < 1.0:
            raise ObjectSceneError(
                obj,
                "spin",
                f"moves vertices faster than light (speed {speed:.3g} >= 1 at t = {t_hat:g}); "
                "slow the spin or the object",
            )

    def kinds(self, obj) -> tuple[str, str]:
        """:func:`classify_motion` of ``obj``, kept while its motion and spin stay the same."""
        return self._kind_entry(obj)[2]

    def _kind_entry(self, obj) -> list:
        motion, spin = getattr(obj, "motion", None), getattr(obj, "spin", None)
        entry = self._kinds.get(obj)
        if entry is None or entry[0] is not motion or entry[1] is not spin:
            entry = self._kinds.put(obj, [motion, spin, classify_motion(obj), None, None])
        return entry

    def _spin_always_below_c(self, obj, points: np.ndarray) -> bool:
        """Whether no vertex of ``obj`` can reach c at any time: for a motion of constant speed
        v (uniform, circular), |β + (ω/γ) × R P| <= v + |ω| ρ / γ, ρ the vertices' largest
        distance from the spin axis (in the object frame the axis is R₀ᵀ â, R₀ the initial
        rotation, whatever the angle: a turn about â keeps the distance from it)."""
        entry = self._kind_entry(obj)
        if entry[3] is None or entry[3][0] is not obj.mesh:
            motion, spin = obj.motion, obj.spin
            if getattr(motion, "is_uniform", False):
                speed = float(np.linalg.norm(np.asarray(motion.velocity(0.0), dtype=np.float64)))
            elif isinstance(motion, CircularOrbit):
                speed = motion.speed
            else:
                speed = None
            safe, drift = False, None
            if speed is not None:
                inv_gamma = float(inverse_gamma_of(np.array([speed, 0.0, 0.0])))
                axis = np.asarray(spin.initial, dtype=np.float64).T @ np.asarray(spin.axis)
                reach = float(np.linalg.norm(np.cross(points, axis), axis=1).max())
                safe = bool(speed + abs(spin.rate) * reach * inv_gamma < 1.0)
                drift = spin_speed_drift_bound(motion, spin, reach)
            entry[3] = (obj.mesh, safe, drift)
            entry[4] = None
        return entry[3][1]

    def bounds(self, obj, uniforms: dict, radius: float) -> tuple[np.ndarray, float] | None:
        """Balls that hold every point ``obj`` can show this frame: ``(centres (n, 3), radius)``
        relative to the camera event (world frame), or None where they hold the camera.

        Each vertex's emission point lies within ``radius`` (its mesh's, about the object's
        origin: eq 13 only contracts) of the origin at its retarded time, and that time lies
        in the delay window of its motion (motion_table.delay_window): balls about the
        origin at sampled delays of the window, the radius grown by half the distance
        between samples, hold them all. An object at rest has one ball; uniform motion the
        closed-form window (:func:`~terrell.physics.retarded.uniform_delay_window`);
        tabulated motion the samples of this frame's table over its window (at most 64).
        """
        kind = int(uniforms["u_motion_kind"])
        if kind == 0:
            centres, grown = np.asarray([uniforms["u_offset"]], dtype=np.float64), radius
        elif kind == 1:
            origin = np.asarray(uniforms["u_origin_now"], dtype=np.float64)
            beta = np.asarray(uniforms["u_object_velocity"], dtype=np.float64)
            inv_gamma = float(uniforms["u_object_inv_gamma"])
            window = uniform_delay_window(origin, beta, inv_gamma * inv_gamma, radius)
            if window is None:
                return None
            d = np.linspace(window[0], window[1], _CULL_SAMPLES)
            slack = 0.5 * float(np.linalg.norm(beta)) * (d[1] - d[0])
            centres, grown = origin - d[:, None] * beta, radius + slack
        else:
            state = self._states.get(obj)
            table = None if state is None else state.motion_table
            if table is None:
                return None
            centres, slack = table.window_origins()
            grown = radius + slack
        if not np.all(np.linalg.norm(centres, axis=1) > grown):
            return None
        return centres, grown

    @staticmethod
    def camera_in_object_frame(obj, t_hat: float, camera: np.ndarray) -> np.ndarray:
        """The camera's event (t̂, f(t̂)) as a point of ``obj``'s object frame, ``(3,)``: the
        object at world time t̂ is eq 13's h = g + R P + (1/γ − 1)(n̂·R P) n̂ over its mesh,
        so the camera's offset from the origin, Δx = f − g(t̂), is the point
        P = Rᵀ (Δx + (γ − 1)(Δx·n̂) n̂) (:func:`~terrell.physics.motion.uncontract`, with g,
        β and R at t̂). For an object at rest or in uniform motion without spin this is the
        camera's place in the object's rest frame, where the object stands still."""
        t_hat = float(t_hat)
        dx = np.asarray(camera, dtype=np.float64) - obj.position_at(t_hat)
        if not obj.is_static:
            inv_gamma = inverse_gamma_at(obj.motion, t_hat)  # exact where |v| rounds to 1
            with np.errstate(over="ignore", invalid="ignore"):  # then not finite: no culling
                dx = uncontract(dx, obj.velocity_at(t_hat), inv_gamma)
        return obj.rotation_at(t_hat).T @ dx

    @classmethod
    def camera_outside_body(cls, obj, box: np.ndarray, t_hat: float, camera: np.ndarray) -> bool:
        """Whether the camera's event lies outside ``obj``'s world tube, tested with its
        mesh's bounding box ``(2, 3)`` (:meth:`camera_in_object_frame` outside the box), for
        every kind of motion and spin. (A light ray that enters a closed surface must leave it
        again before it reaches an event outside the tube, nearer the camera: the surface seen
        from behind is hidden; docs/conventions.md.)"""
        return cls._outside_box(obj, box, cls.camera_in_object_frame(obj, t_hat, camera))

    @staticmethod
    def _outside_box(obj, box: np.ndarray, p: np.ndarray) -> bool:
        """Whether the object-frame point ``p`` lies outside ``box`` by more than rounding."""
        if not np.all(np.isfinite(p)):
            return False
        # a tabulated spin is interpolated between its samples on the GPU: a wider margin
        tabulated = not isinstance(obj.spin, (FixedOrientation, ConstantSpin))
        scale = 1.0 + float(np.abs(box).max()) + float(np.abs(p).max())
        margin = (1e-3 if tabulated else 1e-5) * scale
        return bool(np.any(p < box[0] - margin) or np.any(p > box[1] + margin))

    def back_face_uniforms(
        self, obj, gpu, enabled: bool, outside_balls: bool, t_hat: float, camera: np.ndarray
    ) -> dict[str, object]:
        """Compute shader (2)'s back-face culling of a closed mesh (``gpu.closed``) with the
        camera outside the object: outside the balls of :meth:`bounds` (``outside_balls``) or
        else outside its body (:meth:`camera_outside_body`); ``enabled``:
        :attr:`Renderer.back_face_culling`. ``u_cull_back`` leaves out the plain triangles
        whose image turns clockwise; ``u_cull_faces`` (an object at rest or in uniform motion
        without spin: rigid in its rest frame) also whole faces with the camera behind their
        planes in that frame, tessellated or not, and the retarded-time solves of the edges
        between two of them (``u_camera_object``: the camera's place there and a margin for
        float rounding)."""
        out: dict[str, object] = {
            "u_cull_back": 0,
            "u_cull_faces": 0,
            "u_camera_object": (0.0, 0.0, 0.0, 0.0),
        }
        if not (enabled and gpu.closed):
            return out
        p = self.camera_in_object_frame(obj, t_hat, camera)
        if not (outside_balls or self._outside_box(obj, gpu.box, p)):
            return out
        out["u_cull_back"] = 1
        rigid = self.kinds(obj) in (("static", "fixed"), ("uniform", "fixed"))
        if rigid and np.all(np.isfinite(p)):
            margin = 1e-5 * (1.0 + float(np.linalg.norm(p)) + float(gpu.radius))
            out["u_cull_faces"] = 1
            out["u_camera_object"] = (*(float(c) for c in p), margin)
        return out

    @staticmethod
    def outside_view(bounds: tuple[np.ndarray, float] | None, caps: np.ndarray) -> bool:
        """Whether every point of :meth:`bounds` lies beyond one edge of the image (object
        view culling: nothing of the object is dispatched;
        :func:`~terrell.physics.projection.balls_outside_view`, ``caps``:
        :func:`~terrell.physics.projection.outside_view_caps` in the world frame)."""
        return bounds is not None and balls_outside_view(bounds[0], bounds[1], caps)

    def begin_frame(self, slots: int) -> None:
        """Zero the counters of ``slots`` moving objects (one write for the frame)."""
        size = 16 * max(1, slots)
        if self.counters.size < size:
            self.counters.release()
            self.counters = self.ctx.buffer(reserve=2 * size)
        self.counters.write(bytes(size))

    def bind(self) -> None:
        """Bind the objects' retarded-time histories (binding 5), the frame's counters (6) and
        the motion tables (texture unit ``TEXEL_UNITS["motion_table"]``) for the compute
        stages and the draws (each object's record or uniforms say where its regions are)."""
        self.histories.buffers["history"].bind_to_storage_buffer(5)
        self.counters.bind_to_storage_buffer(6)
        self.tables.arrays["motion_table"].use("motion_table")

    def read_counters(self, slots: int) -> np.ndarray:
        """The frame's counters, ``(slots, 4)`` uint32 (one read, after every dispatch)."""
        if slots == 0:
            return np.zeros((0, 4), "u4")
        return np.frombuffer(self.counters.read(16 * slots), "u4").reshape(slots, 4)

    def stats(self, obj, n_vertices: int, settings, counters: np.ndarray) -> RetardedStats:
        """``obj``'s :class:`RetardedStats` from its row of :meth:`read_counters`."""
        total, unconverged, most, _ = (int(c) for c in counters)
        return RetardedStats(
            solver=self.solver_for(obj, settings),
            initial_guess=getattr(settings, "initial_guess", "extrapolate"),
            vertices=n_vertices,
            mean_iterations=float(total) / max(1, n_vertices),
            max_iterations=int(most),
            unconverged=int(unconverged),
        )


def _hermite_row0(table: MotionTable, i: int, s: float) -> np.ndarray:
    """Row 0 of ``table`` (g − f at the table's frame, τ) at position ``s`` after sample
    ``i``, ``(4,)`` float64: one sample of :meth:`MotionTable.state_at` (its cubic Hermite
    interpolant), without the shift."""
    a0, a1 = table.data[0, i], table.data[0, i + 1]
    b0, b1 = table.data[1, i], table.data[1, i + 1]
    s2, s3 = s * s, s * s * s
    h00, h10 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s
    h01, h11 = -2 * s3 + 3 * s2, s3 - s2
    return h00 * a0 + h01 * a1 - table.step * (h10 * b0 + h11 * b1)
