#version 450
// The star field (docs/sky.md): one point per star, infinitely far, at rest in the world.
// CPU reference: terrell/physics/sky.py (seen_directions, star_flux_xyz, splat_stars).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "spectral.glsl"

in vec3 in_direction;  // unit world direction towards the star
in vec2 in_star;       // (ln(T / T_ref), the disc's solid angle at rest in sr)
uniform int u_row;            // Doppler-table row of the T_ref blackbody
uniform float u_focal_px;     // f * height / 2: a pixel's solid angle is cos^3(psi) / f_px^2
uniform float u_brightness;   // sky.star_brightness
uniform vec4 u_contraction;   // measured view: (n, 1/gamma) of the camera's motion; else 1/gamma = 1
flat out vec3 v_rgb;          // linear sRGB radiance of the whole star on one pixel
flat out vec2 v_px;           // its position in pixels, (0, 0) the top-left corner

void main() {
    // measured view (camera at rest here): the direction of the star's position simultaneous
    // with the camera in its frame, k with its part along n contracted by 1/gamma
    vec3 k = in_direction - (1.0 - u_contraction.w) * dot(in_direction, u_contraction.xyz)
                            * u_contraction.xyz;
    vec4 seen = camera_frame(normalize(k));  // eq 4-5 with q = k: aberration and eta
    vec3 D = normalize(seen.xyz);
    float eta = seen.w;
    float log_eta = log(eta);
    // The radiance of the blackbody at eta T (the row's at ln(eta T / T_ref)), with the effect
    // switches as every emitter's (spectral.glsl: effect_ln_xyz, gain eta^4), over the solid
    // angle Omega / eta^2 (dOmega'/dOmega = 1 / eta^2), per pixel solid angle.
    vec3 ln_xyz = effect_ln_xyz(doppler_ln_xyz(u_row, log_eta + in_star.x),
                                doppler_ln_xyz(u_row, in_star.x), 4.0 * log_eta);
    vec3 xyz = exp(min(ln_xyz, vec3(80.0)));
    float cos_axis = max(-(u_view * D).z, 1e-6);
    float per_pixel = in_star.y * u_brightness / (eta * eta)
                      * (u_focal_px * u_focal_px) / (cos_axis * cos_axis * cos_axis);
    v_rgb = u_xyz_to_rgb * (xyz * per_pixel);
    vec4 clip = clip_from_camera_frame(D);
    v_px = pixel_from_clip(clip);
    // depth 0: infinitely far (reversed Z); behind the camera w <= 0 and the point is clipped
    gl_Position = vec4(clip.xy, 0.0, clip.w);
}
