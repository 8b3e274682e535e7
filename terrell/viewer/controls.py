"""What the viewer's keys do: the flight, the clocks and the picture settings (no GL here).

:class:`Pilot` holds everything the keys change and advances the flight by one frame
(:meth:`Pilot.tick`): the wall clock drives the camera's proper time τ (times the time rate),
and the flight integrator (:mod:`terrell.physics.flight`) gives the world time t̂, which
advances by γ dτ. The objects keep their scripted motions because the scene is rendered at t̂.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..physics.flight import FlightState
from ..physics.projection import TESSELLATION_MODES
from ..scene.model import Scene

__all__ = [
    "BINDINGS",
    "EFFECT_SWITCHES",
    "EffectSwitch",
    "Pilot",
    "ReplayPath",
    "THROTTLE_STEPS",
]

#: The throttle has this many steps each way: full throttle is ``Pilot.acceleration``.
THROTTLE_STEPS = 4
#: Turn rate of the arrow keys and the roll keys, radians per second of wall time.
TURN_RATE = math.radians(60.0)
#: Range of the time rate (proper time per wall second), changed by factors of 2.
TIME_RATE_RANGE = (1.0 / 64.0, 64.0)
#: Exposure step of the exposure keys, EV stops.
EXPOSURE_STEP = 0.5

#: (key, action, what it does) — keys are moderngl-window key names; ``hold`` actions act
#: while the key is down, the others once per press. The order is that of the help page.
BINDINGS: tuple[tuple[str, str, str], ...] = (
    ("W", "throttle_up", "throttle up one step (thrust along the view)"),
    ("S", "throttle_down", "throttle down one step (below zero: thrust against the view)"),
    ("X", "hold_velocity", "throttle to zero: hold the current velocity"),
    ("BACKSPACE", "stop", "stop dead (at rest in the world frame, same view)"),
    ("LEFT", "hold:yaw_left", "turn left (or drag the mouse)"),
    ("RIGHT", "hold:yaw_right", "turn right"),
    ("UP", "hold:pitch_up", "look up"),
    ("DOWN", "hold:pitch_down", "look down"),
    ("Q", "hold:roll_left", "roll left"),
    ("E", "hold:roll_right", "roll right"),
    ("SPACE", "pause", "pause / run time"),
    ("LEFT_BRACKET", "slower", "halve the time rate"),
    ("RIGHT_BRACKET", "faster", "double the time rate"),
    ("T", "tessellation", "next tessellation mode (adaptive, outline, off)"),
    ("G", "wireframe", "wireframe overlay on / off"),
    ("MINUS", "exposure_down", "exposure down half a stop"),
    ("EQUAL", "exposure_up", "exposure up half a stop"),
    ("NUMBER_0", "exposure_reset", "exposure back to the scene's"),
    ("A", "exposure_auto", "automatic exposure on / off"),
    ("R", "dynamic_resolution", "dynamic resolution on / off"),
    ("I", "hud", "HUD on / off"),
    ("H", "help", "this help"),
    ("ESCAPE", "quit", "quit (writes --record)"),
)


@dataclass
class EffectSwitch:
    """A picture effect the viewer switches with a key (one of NUMBER_1 ... NUMBER_9).

    Attributes
    ----------
    key : str
        moderngl-window key name, e.g. ``"NUMBER_1"``.
    name : str
        Shown on the HUD and the help page.
    get, set : callable
        ``get(scene, renderer) -> bool`` and ``set(scene, renderer, on)``.
    """

    key: str
    name: str
    get: Callable[[Scene, object], bool]
    set: Callable[[Scene, object, bool], None]


#: Effect switches: a module that adds an effect appends an :class:`EffectSwitch` here.
EFFECT_SWITCHES: list[EffectSwitch] = []


class ReplayPath:
    """A scene camera's worldline flown on the proper-time clock (``--replay``).

    World time advances by dt̂ = γ(t̂) dτ (midpoint rule); the camera state at t̂ is the
    scene camera's (its keyframes, exactly as ``terrell render --time t̂`` evaluates them).
    """

    def __init__(self, camera) -> None:
        self.camera = camera

    def state_at(self, t: float, proper_time: float, like: FlightState) -> FlightState:
        cam = self.camera
        state = FlightState.from_camera(
            t, cam.position_at(t), cam.velocity_at(t), cam.forward_at(t), cam.up_at(t)
        )
        return FlightState(
            state.time,
            state.position,
            state.rapidity,
            state.direction,
            state.axes,
            proper_time,
            like.max_rapidity,
        )

    def gamma(self, t: float) -> float:
        v = self.camera.velocity_at(t)
        return 1.0 / math.sqrt((1.0 - float(np.linalg.norm(v))) * (1.0 + float(np.linalg.norm(v))))

    def advance(self, state: FlightState, dtau: float) -> FlightState:
        half = state.time + 0.5 * dtau * self.gamma(state.time)
        t = state.time + dtau * self.gamma(half)
        return self.state_at(t, state.proper_time + dtau, state)


@dataclass
class Pilot:
    """The viewer's state that keys change, and the flight it integrates.

    Attributes
    ----------
    flight : FlightState
        The camera now.
    acceleration : float
        Full-throttle proper acceleration, units of c per unit of proper time.
    throttle : int
        -THROTTLE_STEPS ... THROTTLE_STEPS; the thrust is acceleration * throttle / steps.
    time_rate : float
        Proper time per wall second (TIME_RATE_RANGE).
    paused : bool
    replay : ReplayPath or None
        Fly this path instead of the keys' (flight keys are ignored).
    tessellation, wireframe, exposure : picture settings (the scene's to start).
    show_hud, show_help, dynamic_resolution : bool
    """

    flight: FlightState
    acceleration: float = 0.5
    throttle: int = 0
    time_rate: float = 1.0
    paused: bool = False
    replay: ReplayPath | None = None
    tessellation: str = "adaptive"
    wireframe: bool = False
    exposure: float = 0.0
    scene_exposure: float = 0.0
    #: exposure chosen from the picture (terrell.image.auto_exposure), when it exists
    auto_exposure: bool = False
    can_auto_expose: bool = False
    scene_auto_exposure: bool = False  # the scene's exposure is "auto"
    show_hud: bool = True
    show_help: bool = False
    dynamic_resolution: bool = True
    quit: bool = False
    held: set[str] = field(default_factory=set)
    pending_turn: np.ndarray = field(default_factory=lambda: np.zeros(3))  # yaw, pitch, roll
    #: set when a setting changed that needs a new frame (not the clock or the view)
    dirty: bool = True

    @property
    def thrust(self) -> float:
        """The proper acceleration now (along the view; < 0 against it)."""
        return self.acceleration * self.throttle / THROTTLE_STEPS

    def act(self, action: str, scene: Scene | None = None, renderer=None) -> None:
        """Do a once-per-press action of :data:`BINDINGS` (or an effect switch's key)."""
        flying = self.replay is None
        if action == "throttle_up" and flying:
            self.throttle = min(self.throttle + 1, THROTTLE_STEPS)
        elif action == "throttle_down" and flying:
            self.throttle = max(self.throttle - 1, -THROTTLE_STEPS)
        elif action == "hold_velocity" and flying:
            self.throttle = 0
        elif action == "stop" and flying:
            self.throttle = 0
            self.flight = self.flight.stopped()
        elif action == "pause":
            self.paused = not self.paused
        elif action == "slower":
            self.time_rate = max(self.time_rate / 2.0, TIME_RATE_RANGE[0])
        elif action == "faster":
            self.time_rate = min(self.time_rate * 2.0, TIME_RATE_RANGE[1])
        elif action == "tessellation":
            modes = list(TESSELLATION_MODES)
            self.tessellation = modes[(modes.index(self.tessellation) + 1) % len(modes)]
        elif action == "wireframe":
            self.wireframe = not self.wireframe
        elif action == "exposure_up":
            self.exposure += EXPOSURE_STEP
            self.auto_exposure = False
        elif action == "exposure_down":
            self.exposure -= EXPOSURE_STEP
            self.auto_exposure = False
        elif action == "exposure_reset":
            self.exposure = self.scene_exposure
            self.auto_exposure = self.scene_auto_exposure and self.can_auto_expose
        elif action == "exposure_auto":
            self.auto_exposure = self.can_auto_expose and not self.auto_exposure
        elif action == "dynamic_resolution":
            self.dynamic_resolution = not self.dynamic_resolution
        elif action == "hud":
            self.show_hud = not self.show_hud
        elif action == "help":
            self.show_help = not self.show_help
        elif action == "quit":
            self.quit = True
        elif action.startswith("effect:"):
            switch = next(s for s in EFFECT_SWITCHES if s.key == action[7:])
            switch.set(scene, renderer, not switch.get(scene, renderer))
        self.dirty = True

    def look(self, yaw: float = 0.0, pitch: float = 0.0, roll: float = 0.0) -> None:
        """Queue a turn (radians) for the next tick (mouse drags)."""
        if self.replay is None:
            self.pending_turn += (yaw, pitch, roll)

    def turning(self) -> bool:
        """Whether the view turns this frame (a drag or a held turn key)."""
        return bool(np.any(self.pending_turn != 0.0)) or any(
            h.startswith(("yaw", "pitch", "roll")) for h in self.held
        )

    def tick(self, wall_seconds: float) -> None:
        """Advance the flight by one frame of ``wall_seconds`` of wall time."""
        wall = max(float(wall_seconds), 0.0)
        if self.replay is None:
            key_turn = np.array(
                [
                    ("yaw_right" in self.held) - ("yaw_left" in self.held),
                    ("pitch_up" in self.held) - ("pitch_down" in self.held),
                    ("roll_right" in self.held) - ("roll_left" in self.held),
                ],
                dtype=np.float64,
            )
            turn = self.pending_turn + key_turn * TURN_RATE * wall
            if np.any(turn != 0.0):
                self.flight = self.flight.turned(*turn)
        self.pending_turn = np.zeros(3)
        if self.paused or wall == 0.0:
            return
        dtau = wall * self.time_rate
        if self.replay is not None:
            self.flight = self.replay.advance(self.flight, dtau)
        else:
            self.flight = self.flight.advanced(dtau, self.thrust)

    def changing(self, scene_static: bool) -> bool:
        """Whether the picture changes from frame to frame (time runs and something moves,
        or the view turns): the viewer then holds its frame rate (dynamic resolution)."""
        if self.turning():
            return True
        if self.paused:
            return False
        moving = self.flight.rapidity > 0.0 or self.thrust != 0.0 or self.replay is not None
        return moving or not scene_static
