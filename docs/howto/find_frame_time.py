"""Find the frame time t̂ at which a point at rest appears straight ahead of the camera.

Usage: python find_frame_time.py SCENE.toml X Y Z [T_MIN T_MAX]

The camera sees the point along the past light ray (eq 4-5): its world-frame offset
q = point - f(t̂), aberrated into the camera frame by the camera's velocity at t̂. The
script finds where the apparent direction's azimuth from ``forward`` (about ``up``) changes
sign, by bisection, and prints that t̂.
"""

import sys

import numpy as np

import terrell
from terrell.physics.light import camera_frame_directions


def azimuth(scene, point, t):
    """Signed angle (radians) from the camera's forward to where ``point`` appears at t."""
    cam = scene.camera
    q = np.asarray(point, dtype=float) - cam.position_at(t)
    apparent, _ = camera_frame_directions(q[None, :], cam.velocity_at(t))
    forward, up = cam.forward_at(t), cam.up_at(t)
    right = np.cross(forward, up)
    return float(np.arctan2(apparent[0] @ right, apparent[0] @ forward))


def frame_time(scene, point, t_min, t_max, steps=200):
    """The t̂ in [t_min, t_max] where ``point`` crosses the view's centre line."""
    times = np.linspace(t_min, t_max, steps)
    angles = [azimuth(scene, point, t) for t in times]
    for i in range(steps - 1):
        a, b = angles[i], angles[i + 1]
        if a == 0.0 or (a < 0.0) != (b < 0.0) and abs(a - b) < np.pi:
            lo, hi = times[i], times[i + 1]
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if (azimuth(scene, point, mid) < 0.0) == (a < 0.0):
                    lo = mid
                else:
                    hi = mid
            return 0.5 * (lo + hi)
    raise SystemExit(f"the point does not cross the view between t = {t_min} and {t_max}")


if __name__ == "__main__":
    scene = terrell.load_scene(sys.argv[1])
    point = [float(v) for v in sys.argv[2:5]]
    t_min, t_max = (float(v) for v in sys.argv[5:7]) if len(sys.argv) > 5 else (-100.0, 100.0)
    print(f"{frame_time(scene, point, t_min, t_max):.4f}")
