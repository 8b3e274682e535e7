"""The one place for numerical tolerances and limits used across terrell."""

#: Largest speed (units of c) a scene may give; |v| must be strictly below 1.
MAX_SPEED_EXCLUSIVE = 1.0

#: Speeds are considered zero (no boost applied) below this.
SPEED_EPS = 1e-15

#: Retarded-time fixed-point iteration (paper eq 15): stop when |t_{k+1} - t_k| < delta.
RETARDED_TIME_DELTA = 1e-4
RETARDED_TIME_MAX_ITERATIONS = 1000

#: Points whose camera-frame view depth is below this many near-plane distances are
#: treated as behind the camera by the tessellation-factor stage.
BEHIND_CAMERA_W = 1e-6

#: GPU projection must match the float64 NumPy reference to this relative tolerance.
GPU_PROJECTION_RTOL = 1e-4

#: Spectral Doppler look-up table: ln(eta) range and samples (error stated in docs/colour.md).
DOPPLER_LUT_LOG_ETA_RANGE = (-12.0, 12.0)
DOPPLER_LUT_SAMPLES = 4096

#: A fragment whose interpolated surface point projects farther than this fraction of the
#: image diagonal from the pixel it is drawn in belongs to a flat sub-triangle that wraps
#: around the camera, and is discarded (never a visible surface: real tessellation error is
#: a few pixels at most).
MAX_FRAGMENT_ERROR_FRACTION = 0.02
MAX_FRAGMENT_ERROR_PX = 8.0
