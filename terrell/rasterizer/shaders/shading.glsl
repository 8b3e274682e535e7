// Relativistic Phong shading (PAPER.md §3.3 and §4.3), shared by the fragment stage (Phong
// interpolation) and the evaluation stage (relativistic Gouraud interpolation).
// Objects at rest: Phong in the world frame, view vector towards the camera's position at t^,
// then the Doppler shift by eta. Moving objects: the light's and the view's photons are
// boosted into the object's comoving frame at the point's retarded time, Phong is evaluated
// there with the comoving-frame normal, and both Doppler factors are applied exactly.
// CPU reference: terrell/physics/shading.py (received_phong_xyz_fast), docs/shading.md.

#define MAX_LIGHTS 8

#ifdef CONST_u_n_lights  // a specialised program: the light loop is unrolled
const int u_n_lights = CONST_u_n_lights;
#else
uniform int u_n_lights;
#endif
uniform vec3 u_light_to[MAX_LIGHTS];        // unit vector towards each light (world frame)
uniform float u_light_intensity[MAX_LIGHTS];
uniform int u_row_reflected[MAX_LIGHTS];    // 1-D LUT row of rho(lambda, T_s) B(lambda, T_light)
uniform int u_row_light[MAX_LIGHTS];        // 1-D LUT row of B(lambda, T_light)
uniform int u_row_emission;                 // 1-D LUT row of B(lambda, T_s)
uniform int u_layer_reflected[MAX_LIGHTS];  // 2-D LUT layer of the moving-object reflection
uniform vec4 u_phong;                       // (ambient, diffuse, specular, shininess)
uniform float u_emission;
#ifdef CONST_u_gouraud  // a specialised program (rasterizer/programs.py): folded away
const int u_gouraud = CONST_u_gouraud;
#else
uniform int u_gouraud;  // 1: relativistic Gouraud, 0: Phong per pixel
#endif
#ifdef CONST_u_has_emission  // a specialised program (rasterizer/programs.py): folded away
const int u_has_emission = CONST_u_has_emission;
#else
uniform int u_has_emission;  // 1: the material emits (u_emission > 0)
#endif
uniform vec2 u_blink;                       // (period, duty) of the emission, proper time

#ifdef DEFERRED_RESOLVE
// The deferred pass (deferred.frag.glsl) shades pixels of several objects at rest: each
// pixel's material comes from its record (g_material), not from the object's uniforms.
#define MATERIAL_PHONG g_material.phong
#define MATERIAL_EMISSION g_material.emission.x
#define MATERIAL_HAS_EMISSION (g_material.emission.x > 0.0)
#define MATERIAL_ROW_REFLECTED(l) g_material.rows_reflected[l]
#define MATERIAL_ROW_EMISSION int(g_material.emission.y)
#define MATERIAL_LAYER_REFLECTED(l) g_material.layers_reflected[l]
#else
#define MATERIAL_PHONG u_phong
#define MATERIAL_EMISSION u_emission
#define MATERIAL_HAS_EMISSION (u_has_emission != 0 && u_emission > 0.0)
#define MATERIAL_ROW_REFLECTED(l) u_row_reflected[l]
#define MATERIAL_ROW_EMISSION u_row_emission
#define MATERIAL_LAYER_REFLECTED(l) u_layer_reflected[l]
#endif

#ifdef REST_FRAME_COLOURS
// Camera at rest and object at rest (a specialised program): eta = 1 at every pixel, so the
// colours are computed once per frame on the CPU, exactly (spectra.doppler_shifted_xyz), and
// given in linear sRGB: in this variant surface_xyz returns linear sRGB and the fragment
// stage skips the XYZ -> RGB step (a linear map, so the sum is the same).
uniform vec3 u_rest_reflected_rgb[MAX_LIGHTS];
uniform vec3 u_rest_light_rgb[MAX_LIGHTS];
uniform vec3 u_rest_emission_rgb;
#define STATIC_REFLECTED_XYZ(l, log_eta) u_rest_reflected_rgb[l]
#define STATIC_LIGHT_XYZ(l, log_eta) u_rest_light_rgb[l]
#define STATIC_EMISSION_XYZ(log_eta) u_rest_emission_rgb
#else
#define STATIC_REFLECTED_XYZ(l, log_eta) doppler_xyz(MATERIAL_ROW_REFLECTED(l), log_eta)
#define STATIC_LIGHT_XYZ(l, log_eta) doppler_xyz(u_row_light[l], log_eta)
#define STATIC_EMISSION_XYZ(log_eta) doppler_xyz(MATERIAL_ROW_EMISSION, log_eta)
#endif

#ifdef ALBEDO_BASIS
// Per-pixel albedo (albedo.glsl): each term is the g_albedo-weighted sum of the basis' terms.
#undef STATIC_REFLECTED_XYZ
#undef STATIC_EMISSION_XYZ
#ifdef REST_FRAME_COLOURS
#define STATIC_REFLECTED_XYZ(l, log_eta) \
    (g_albedo.r * u_rest_basis_rgb[3 * (l)] + g_albedo.g * u_rest_basis_rgb[3 * (l) + 1] \
     + g_albedo.b * u_rest_basis_rgb[3 * (l) + 2])
#define STATIC_EMISSION_XYZ(log_eta) \
    (g_albedo.r * u_rest_emission_basis_rgb[0] + g_albedo.g * u_rest_emission_basis_rgb[1] \
     + g_albedo.b * u_rest_emission_basis_rgb[2])
#else
#define STATIC_REFLECTED_XYZ(l, log_eta) \
    (g_albedo.r * doppler_xyz(u_row_basis[3 * (l)], log_eta) \
     + g_albedo.g * doppler_xyz(u_row_basis[3 * (l) + 1], log_eta) \
     + g_albedo.b * doppler_xyz(u_row_basis[3 * (l) + 2], log_eta))
#define STATIC_EMISSION_XYZ(log_eta) \
    (g_albedo.r * doppler_xyz(u_row_emission_basis.x, log_eta) \
     + g_albedo.g * doppler_xyz(u_row_emission_basis.y, log_eta) \
     + g_albedo.b * doppler_xyz(u_row_emission_basis.z, log_eta))
#endif
#define MOVING_REFLECTED_XYZ(l, x, y) \
    (g_albedo.r * doppler_xyz_2d(u_layer_basis[3 * (l)], x, y) \
     + g_albedo.g * doppler_xyz_2d(u_layer_basis[3 * (l) + 1], x, y) \
     + g_albedo.b * doppler_xyz_2d(u_layer_basis[3 * (l) + 2], x, y))
#define MOVING_EMISSION_XYZ(x) STATIC_EMISSION_XYZ(x)
#else
#define MOVING_REFLECTED_XYZ(l, x, y) doppler_xyz_2d(MATERIAL_LAYER_REFLECTED(l), x, y)
#define MOVING_EMISSION_XYZ(x) doppler_xyz(MATERIAL_ROW_EMISSION, x)
#endif

// ln XYZ over (ln eta, ln eta + ln eta_light), spectra.doppler_lut_2d (a texture array: its
// 28.7 MB layers would fill a storage buffer's guaranteed size; rasterizer/lut.py)
uniform sampler2DArray u_lut2d;
uniform vec4 u_lut2d_range;      // (ln eta lo, hi, s = ln(eta eta_light) lo, hi)
uniform ivec2 u_lut2d_samples;   // (n_eta, n_shift)
uniform vec3 u_lut2d_fine;       // (lo_f, hi_f, r - 1): ln eta step / r in [lo_f, hi_f]
uniform vec3 u_lut2d_shift_fine; // likewise for s

// w(v) (n - 1) / w(hi), w(v) = (v - lo) + (r - 1)(clamp(v, lo_f, hi_f) - lo_f): the samples
// of a banded axis are uniform in w (spectra.lut_2d_log_eta_grid, lookup_doppler_lut_2d)
float lut2d_axis(float v, float lo, float hi, vec3 fine, int n) {
    float w = v - lo + fine.z * (clamp(v, fine.x, fine.y) - fine.x);
    float w_hi = hi - lo + fine.z * (fine.y - fine.x);
    return w / w_hi * float(n - 1);
}

vec3 doppler_ln_xyz_2d(int layer, float log_eta, float log_eta_light) {
    // columns: ln eta; rows: the light's total shift s = ln eta + ln eta_light
    vec2 u = vec2(lut2d_axis(log_eta, u_lut2d_range.x, u_lut2d_range.y, u_lut2d_fine,
                             u_lut2d_samples.x),
                  lut2d_axis(log_eta + log_eta_light, u_lut2d_range.z, u_lut2d_range.w,
                             u_lut2d_shift_fine, u_lut2d_samples.y));
    ivec2 i = clamp(ivec2(floor(u)), ivec2(0), u_lut2d_samples - 2);
    vec2 f = u - vec2(i);  // outside [0, 1] beyond the table: linear extrapolation
    vec3 a = texelFetch(u_lut2d, ivec3(i.x, i.y, layer), 0).xyz;
    vec3 b = texelFetch(u_lut2d, ivec3(i.x + 1, i.y, layer), 0).xyz;
    vec3 c = texelFetch(u_lut2d, ivec3(i.x, i.y + 1, layer), 0).xyz;
    vec3 e = texelFetch(u_lut2d, ivec3(i.x + 1, i.y + 1, layer), 0).xyz;
    return mix(mix(a, b, f.x), mix(c, e, f.x), f.y);
}

vec3 doppler_xyz_2d(int layer, float log_eta, float log_eta_light) {
#ifdef EFFECT_SWITCHED
    // the reflection's bolometric gain: eta^4 of its emission, eta_L^2 of the light's
    // irradiance in the object frame (docs/shading.md)
    vec3 ln_xyz = effect_ln_xyz(doppler_ln_xyz_2d(layer, log_eta, log_eta_light),
                                doppler_ln_xyz_2d(layer, 0.0, 0.0),
                                4.0 * log_eta + 2.0 * log_eta_light);
#else
    vec3 ln_xyz = doppler_ln_xyz_2d(layer, log_eta, log_eta_light);
#endif
    return exp(min(ln_xyz, vec3(80.0)));
}

// A photon travelling along unit u (world frame) seen from the frame moving with beta:
// (its unit direction there, its energy there / in the world frame = gamma (1 - beta.u)).
vec4 photon_in_frame(vec3 u, vec3 beta, float inv_gamma) {
    float b = length(beta);
    if (b == 0.0) {
        return vec4(u, 1.0);
    }
    float g = 1.0 / inv_gamma;
    vec3 n = beta / b;
    vec3 un = u - n;
    // 1 - b (n.u) = (1 - b) + b (1 - n.u), with 1 - b = (1/gamma^2) / (1 + b): no cancellation
    float energy = g * (inv_gamma * inv_gamma / (1.0 + b) + 0.5 * b * dot(un, un));
    vec3 spatial = u + (g * g / (1.0 + g) * dot(beta, u) - g) * beta;
    return vec4(normalize(spatial), energy);
}

float phong_specular(vec3 n, vec3 L, vec3 v) {
    float rdv = max(dot(reflect(-L, n), v), 0.0);
    return MATERIAL_PHONG.z * (MATERIAL_PHONG.w > 0.0 ? pow(rdv, MATERIAL_PHONG.w) : 1.0);
}

float blink_factor(double proper_time) {
    if (u_blink.x <= 0.0) {
        return 1.0;
    }
    double phase = proper_time / double(u_blink.x);
    return phase - floor(phase) < double(u_blink.y) ? 1.0 : 0.0;
}

// The normal the vertex stages pass on: world axes for an object at rest (rotated once per
// vertex, not per pixel), the object frame for a moving one (its spin is applied per point).
vec3 shading_normal(vec3 N) {
    return u_motion_kind == 0 ? u_rotation * N : N;
}

// Received XYZ of a surface point at rest in the world frame (normal N, unit vector
// to_camera towards the camera event in the world frame, light-travel delay d) seen with
// Doppler factor exp(log_eta): Phong in the world frame, then the Doppler shift (PAPER.md
// §3.3). The forward stages take the material from the object's uniforms, the deferred pass
// from the pixel's record (MATERIAL_* above).
vec3 rest_surface_xyz(vec3 N, vec3 to_camera, float log_eta, float d) {
    vec3 n = normalize(N);
    if (dot(n, to_camera) < 0.0) {
        n = -n;  // seen from behind: shade the side that faces the camera
    }
    vec3 xyz = vec3(0.0);
    for (int l = 0; l < u_n_lights; ++l) {
        vec3 L = u_light_to[l];
        float ndl = dot(n, L);
        float diffuse = MATERIAL_PHONG.x + MATERIAL_PHONG.y * max(ndl, 0.0);
        float specular = ndl > 0.0 ? phong_specular(n, L, to_camera) : 0.0;
        xyz += u_light_intensity[l] * (diffuse * STATIC_REFLECTED_XYZ(l, log_eta)
                                       + specular * STATIC_LIGHT_XYZ(l, log_eta));
    }
    if (MATERIAL_HAS_EMISSION) {
#ifdef DEFERRED_RESOLVE
        float blink = 1.0;  // blinking objects are not deferred (their clock needs d)
#else
        // a clock at rest in the world frame shows t = t^ - d
        float blink = u_blink.x > 0.0 ? blink_factor(u_proper_time_now - double(d)) : 1.0;
#endif
        xyz += MATERIAL_EMISSION * blink * STATIC_EMISSION_XYZ(log_eta);
    }
    return xyz;
}

// Received XYZ of a surface point moving with velocity beta (1/gamma = inv_gamma) at its
// emission, comoving-frame normal N (world axes), unit vector to_camera towards the camera
// event (world frame), seen with the camera's Doppler factor eta_camera (E_camera / E_world):
// the light's and the view's photons are boosted into the comoving frame, Phong is evaluated
// there, and both Doppler factors are applied exactly (PAPER.md §4.3). The material comes
// from the object's uniforms or, in the deferred pass, from the pixel's record.
vec3 moving_surface_xyz(vec3 N, vec3 to_camera, float eta_camera, vec3 beta, float inv_gamma,
                        float blink) {
    vec3 n = normalize(N);
    vec4 view = photon_in_frame(to_camera, beta, inv_gamma);
    vec3 v = view.xyz;                              // surface -> camera, comoving frame
    float log_eta = log(eta_camera / view.w);       // E_camera / E_object
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    vec3 xyz = vec3(0.0);
    for (int l = 0; l < u_n_lights; ++l) {
        vec4 light = photon_in_frame(-u_light_to[l], beta, inv_gamma);
        vec3 L = -light.xyz;                        // towards the light, comoving frame
        float log_eta_light = log(light.w);         // E_object / E_world
        float ndl = dot(n, L);
        float diffuse = MATERIAL_PHONG.x + MATERIAL_PHONG.y * max(ndl, 0.0);
        float specular = ndl > 0.0 ? phong_specular(n, L, v) : 0.0;
        vec3 reflected = MOVING_REFLECTED_XYZ(l, log_eta, log_eta_light);
        // eta^5 eta_L^3 B(eta eta_L lambda') = eta_L^-2 (eta eta_L)^5 B(eta eta_L lambda')
#ifdef EFFECT_NO_SEARCHLIGHT
        // the light's own rest luminance: no eta_L^-2 either
        vec3 mirrored = doppler_xyz(u_row_light[l], log_eta + log_eta_light);
#else
        vec3 mirrored = exp(-2.0 * log_eta_light)
                        * doppler_xyz(u_row_light[l], log_eta + log_eta_light);
#endif
        xyz += u_light_intensity[l] * (diffuse * reflected + specular * mirrored);
    }
    if (MATERIAL_HAS_EMISSION) {
        xyz += MATERIAL_EMISSION * blink * MOVING_EMISSION_XYZ(log_eta);
    }
    return xyz;
}

// Received XYZ of the surface point emitting at q (relative to the camera event) with delay d
// and normal N from shading_normal, seen by the camera with Doppler factor eta_camera
// (E_camera / E_world of the light from that point: eq 5).
vec3 surface_xyz_seen(vec3 q, vec3 N, float d, float eta_camera) {
    vec3 to_camera = -normalize(q);
    if (u_motion_kind == 0) {
        return rest_surface_xyz(N, to_camera, log(eta_camera), d);
    }
    MotionState m = motion_at(d);
    vec3 n = spin_at(d, m) * N;  // comoving frame (world axes)
    float blink = u_blink.x > 0.0 ? blink_factor(m.proper_time) : 1.0;
    return moving_surface_xyz(n, to_camera, eta_camera, m.beta, m.inv_gamma, blink);
}

// The same at a vertex: eta from the point's apparent position (eq 4-5).
vec3 surface_xyz(vec3 q, vec3 N, float d) {
    return surface_xyz_seen(q, N, d, camera_frame(q).w);
}
