"""The ranges a scene's values must lie in, and the checks that need more than a comparison.

The GPU computes in float32 (largest value 3.4e38, smallest normal 1.2e-38). The bounds
below keep every quantity the shaders form from an accepted scene finite, so that no NaN or
infinity can reach a pixel; docs/scene-format.md ("What is an error, what is a warning")
states them.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

__all__ = [
    "MIN_TEMPERATURE",
    "MAX_LIGHTS",
    "MAX_RADIANCE_SCALE",
    "MAX_SHININESS",
    "MAX_COORDINATE",
    "MIN_SIZE",
    "MAX_ACCELERATION",
    "NEAR_RANGE",
    "FOV_Y_RANGE",
    "MAX_EXPOSURE",
    "speed_problem",
]

#: Lowest colour temperature of a light or material (kelvin). Below it nothing is visible at
#: any Doppler factor the spectral tables cover (e^12 × 1e-3 K = 163 K), and the tables'
#: spectra at η T stay in float64 range.
MIN_TEMPERATURE = 1.0e-3
#: The most lights a scene can have (the shaders' light arrays).
MAX_LIGHTS = 8
#: Largest light intensity, material ambient/diffuse/specular/emission and colour component
#: (image.background, image.wireframe_color): times radiances below 1e8 (a 1e6 K spectrum
#: blue-shifted e^12-fold) and summed over 8 lights, still far inside float32.
MAX_RADIANCE_SCALE = 1.0e12
#: Largest Phong exponent (float32 keeps pow(x, s) exact in form: 0 or 1 at the ends).
MAX_SHININESS = 1.0e6
#: Largest |component| of a position, orbit centre or radius, object extent and world time:
#: a coordinate times the largest Lorentz factor float64 speeds allow (γ < 7e7), squared,
#: stays inside float32.
MAX_COORDINATE = 1.0e9
#: Smallest object size (scale factor): every built-in's and mesh's vertices stay distinct
#: normal float32 numbers (the smallest is 1.2e-38).
MIN_SIZE = 1.0e-30
#: Largest proper acceleration |α| of hyperbolic motion (units of c per unit time).
MAX_ACCELERATION = 1.0e9
#: camera.near: (lowest, highest) in the camera frame; reversed-Z depth near / w stays a
#: normal float32 for every w up to the coordinate bound.
NEAR_RANGE = (1.0e-6, 1.0e6)
#: camera.fov_y in degrees: lowest (inclusive), highest (exclusive).
FOV_Y_RANGE = (1.0e-3, 180.0)
#: Largest |image.exposure| in EV stops (2^100 ≈ 1e30).
MAX_EXPOSURE = 100.0


def speed_problem(velocity: np.ndarray) -> str | None:
    """Why ``velocity`` (units of c) is not a speed below 1, or None when it is.

    The test is exact: 1 − |v|² is formed in rational arithmetic from the float64
    components (a norm that rounds to 0.9999999999999999 does not hide |v| > 1). A speed
    whose float64 norm rounds to 1 is refused too (the Lorentz factor would be infinite).
    """
    v = np.asarray(velocity, dtype=np.float64)
    scale = float(np.abs(v).max())
    if scale > 1e150:  # |v|^2 would overflow; far beyond 1 anyway
        b = scale * float(np.linalg.norm(v / scale))
    else:
        b = float(np.linalg.norm(v))
    if b < 0.999999:  # the float norm is within a few ulp: far from 1
        return None
    if not b < 1.0:
        return f"speed |v| = {b:.6g} must be < 1 (units of c)"
    excess = sum((Fraction(float(x)) ** 2 for x in v), Fraction(0)) - 1
    if excess >= 0:  # the float64 norm rounded below 1
        return f"speed |v| = 1 + {float(excess) / 2:.3g} must be < 1 (units of c)"
    return None
