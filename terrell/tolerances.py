"""The one place for numerical tolerances and limits used across terrell."""

#: Largest speed (units of c) a scene may give; |v| must be strictly below 1.
MAX_SPEED_EXCLUSIVE = 1.0

#: Speeds are considered zero (no boost applied) below this.
SPEED_EPS = 1e-15

#: A constant spin's vertex speeds are found again (rasterizer/moving.py) once the time since
#: the last check could have used this fraction of the margin 1 - speed that it found
#: (physics/motion.py: spin_speed_drift_bound); the rest covers rounding.
SPIN_CHECK_SLACK = 0.5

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

#: 2-D Doppler table of the diffuse/ambient reflection shaded in the object frame
#: (``terrell.physics.spectra.doppler_lut_2d``; error stated in docs/shading.md and
#: docs/accuracy.md): samples (n_eta, n_shift) of the coarse grid and the ranges of ln eta
#: (object -> camera) and of the light's total shift ln(eta eta_light) (eta_light the light's
#: Doppler factor world -> object; the light's spectrum is seen at lambda' eta eta_light, so
#: its structure moves along this axis only). Both axes have the coarse step 1/50. ln eta up
#: to 10 covers camera and object approaching each other at 0.9999c each (below e^-8 every
#: reflection is black); below ln(eta eta_light) = -5 every light is black (its Wien tail),
#: above 10 its Rayleigh-Jeans tail is linear in ln XYZ to 1e-3, which the linear
#: extrapolation continues.
DOPPLER_LUT_2D_SAMPLES = (901, 751)
DOPPLER_LUT_2D_LOG_ETA_RANGE = (-8.0, 10.0)
DOPPLER_LUT_2D_LOG_SHIFT_RANGE = (-5.0, 10.0)
#: The ln eta_light (world -> object) over which the table is held to its stated error: an
#: object up to 0.99997c relative to the lights.
DOPPLER_LUT_2D_LOG_ETA_LIGHT_RANGE = (-5.5, 5.5)
#: (lo, hi, refinement): inside lo <= ln eta <= hi the ln eta step is 1/50 / refinement. There
#: an RGB reflectance rho(eta lambda') varies across the visible (the basis is tabulated at
#: 380-780 nm, the CIE table 360-830 nm: |ln eta| < ln(830/380) = 0.78), and ln XYZ bends on a
#: scale of a few hundredths (red: ΔE 7.5 at step 1/50, 0.2 at 1/400; docs/accuracy.md).
DOPPLER_LUT_2D_LOG_ETA_FINE = (-0.8, 0.8, 8)
#: Likewise for ln(eta eta_light): there CIE D65 (tabulated at 300-780 nm in 5-nm steps, a
#: steep ultraviolet edge) is seen across the CIE table's 360-830 nm: ln(300/830) = -1.02 to
#: ln(780/360) = 0.77 (ΔE 3.7 at step 1/50, 0.4 at 1/200, 0.2 at 1/300). 1461 x 1226 texels
#: of float32 RGBA are 28.7 MB per (surface, light) pair.
DOPPLER_LUT_2D_LOG_SHIFT_FINE = (-1.04, 0.86, 6)

#: Moving objects (terrell/physics/motion.py, retarded.py; docs/retarded-time.md).
#: Hyperbolic motion: |v0 x a_hat| must not exceed this times |v0| (velocity parallel to a).
HYPERBOLIC_PARALLEL_RTOL = 1e-9
#: Adaptive Gauss-Legendre proper-time quadrature: accepted error per unit of world time.
PROPER_TIME_QUADRATURE_TOL = 1e-13
#: A spin's matrices must satisfy |R^T R - I| <= this (entrywise) to count as rotations.
ROTATION_MATRIX_ATOL = 1e-9
#: Safeguarded Newton iteration for retarded times: iteration cap (same stopping rule, eq 15).
RETARDED_TIME_NEWTON_MAX_ITERATIONS = 50
#: Samples of the GPU motion table (g, beta, tau, R at equally spaced world times).
MOTION_TABLE_SAMPLES = 1024

#: The float32 retarded-time path (motion.glsl; closed form and Newton) against the NumPy
#: solver: a delay within RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL d, an emission offset
#: within RETARDED_SINGLE_DELAY_ABS + RETARDED_SINGLE_REL |r| (eq 15's δ absolute, 8 float32
#: ulps relative); the apparent direction then errs by under 1e-6 rad, far under a pixel
#: (docs/retarded-time.md, "Precision"). The fixed point stops within δ/(1 − v) of its root.
RETARDED_SINGLE_DELAY_ABS = 1e-4
RETARDED_SINGLE_REL = 1e-6

#: Triangles drawn untessellated whose every edge is shorter than this on screen (pixels) are
#: shaded at their corners and the colour interpolated (relativistic Gouraud), even with Phong
#: shading: the fragment stage runs once per pixel anyway, so per-pixel shading of a triangle
#: smaller than a pixel adds nothing, but it costs a full shading per covered pixel block per
#: triangle (docs/benchmarks.md). 0 disables it.
VERTEX_SHADING_BELOW_PX = 1.0

#: Compute shader (2) leaves out of the draws a plain triangle that covers no sample point of
#: any pixel (rasterizer/sample_pattern.py): it would make no fragment. A sample nearer to the
#: triangle than this many of the rasterizer's sub-pixel steps (2^-GL_SUBPIXEL_BITS px, the
#: grid its corners are snapped to; each corner moves by at most half a step) counts as
#: covered, so that what the test leaves out the rasterizer would have drawn nothing of.
COVERAGE_MARGIN_SUBPIXELS = 2.0

#: Mesa's llvmpipe corrupts a tessellated draw that generates more than about 1e5 primitives;
#: on llvmpipe the renderer draws the tessellated triangles in batches of at most this many
#: estimated primitives (docs/conventions.md, driver notes).
TESSELLATION_BATCH_PRIMITIVES = 40000

#: Deferred shading (render/shaders/deferred.frag.glsl): the samples of a pixel whose records
#: have the same material and normals equal to this fraction of their length (per component)
#: are shaded once. Flat faces give normals that differ only by float rounding (~1e-7);
#: the colour changes by at most about this fraction times (1 + shininess).
DEFERRED_NORMAL_MERGE = 1e-5

#: Renderer.deferred_shading = "auto" defers an object at rest once its split draws at least
#: this many primitives per image pixel. A performance threshold, measured on llvmpipe
#: (docs/benchmarks.md): the pass costs about one full-screen shading, the draws' shading grows
#: with the primitives; the two paths give the same picture (to 1.4e-4, tests/test_render.py).
DEFERRED_PRIMITIVES_PER_PIXEL = 0.1

#: The same threshold for the primitives of the tessellated triangles of a mesh of flat faces
#: (most triangles' three vertex normals equal to DEFERRED_NORMAL_MERGE): the records of a
#: flat triangle's tessellated pieces merge, so the pass shades each pixel once where the
#: draws shade the pieces' partly covered pixel blocks several times over. A smooth mesh's
#: pieces have records of their own and the pass shades their edge pixels twice (llvmpipe: the
#: cube and the grid at 0.99c 7-12 % faster deferred, the smooth sphere, as dense, 12-19 %
#: slower; the grid untessellated 10 % slower; commit 59d76e6, CHANGELOG.md).
DEFERRED_FLAT_PRIMITIVES_PER_PIXEL = 0.01

#: View culling (compute shader (2), terrell/physics/projection.py: outside_view): a triangle
#: of an object at rest is not drawn when everything it shows lies more than this many pixels
#: beyond one edge of the image. The margin covers the tessellation's error (eq 10 keeps it
#: within a pixel) and a wireframe's line width.
VIEW_CULL_MARGIN_PX = 4.0
#: Triangles whose corner directions are farther apart than this chord (1: 60°) are never
#: view-culled (the test takes the smaller of the two spherical triangles they bound).
VIEW_CULL_MAX_SPREAD = 1.0

#: The flown camera's speed cap (terrell/physics/flight.py), as a rapidity: tanh 10 =
#: 1 − 4.1e-9, γ = cosh 10 = 11013. Seen from it an object at rest ahead has Doppler factor
#: e^10, the end of the Doppler tables' range (DOPPLER_LUT_2D_LOG_ETA_RANGE); beyond ln η ≈ 19
#: float64 cannot tell β from 1.
MAX_FLIGHT_RAPIDITY = 10.0
