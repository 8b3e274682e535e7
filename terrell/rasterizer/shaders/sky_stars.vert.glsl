#version 450
// The star field (docs/sky.md): one point per star, infinitely far, at rest in the world.
// CPU reference: terrell/physics/sky.py (seen_directions, star_flux_xyz, splat_stars).
#include "relativity.glsl"
#include "spectral.glsl"

in vec3 in_direction;  // unit world direction towards the star
in vec2 in_star;       // (ln(T / T_ref), the disc's solid angle at rest in sr)
uniform int u_row;            // Doppler-table row of the T_ref blackbody
uniform float u_focal_px;     // f * height / 2: a pixel's solid angle is cos^3(psi) / f_px^2
uniform float u_brightness;   // sky.star_brightness
flat out vec3 v_rgb;          // linear sRGB radiance of the whole star on one pixel
flat out vec2 v_px;           // its position in pixels, (0, 0) the top-left corner

void main() {
    vec4 seen = camera_frame(in_direction);  // eq 4-5 with q = k: aberration and eta
    vec3 D = normalize(seen.xyz);
    float eta = seen.w;
    // The blackbody at eta T (the row's at ln(eta T / T_ref)) over the solid angle
    // Omega / eta^2 (dOmega'/dOmega = 1 / eta^2), per pixel solid angle.
    vec3 xyz = doppler_xyz(u_row, log(eta) + in_star.x);
    float cos_axis = max(-(u_view * D).z, 1e-6);
    float per_pixel = in_star.y * u_brightness / (eta * eta)
                      * (u_focal_px * u_focal_px) / (cos_axis * cos_axis * cos_axis);
    v_rgb = u_xyz_to_rgb * (xyz * per_pixel);
    vec4 clip = clip_from_camera_frame(D);
    v_px = pixel_from_clip(clip);
    // depth 0: infinitely far (reversed Z); behind the camera w <= 0 and the point is clipped
    gl_Position = vec4(clip.xy, 0.0, clip.w);
}
