#version 450
// Phong shading in the world frame (the light's and the objects' rest frame) with the view
// vector towards the camera's position at t^, then the exact Doppler shift by eta.
#include "relativity.glsl"
#include "spectral.glsl"

#define MAX_LIGHTS 8

in vec3 v_q;
in vec3 v_normal;
flat in int v_triangle;
out vec4 frag_color;

uniform int u_n_lights;
uniform vec3 u_light_to[MAX_LIGHTS];        // unit vector towards each light (world frame)
uniform float u_light_intensity[MAX_LIGHTS];
uniform int u_row_reflected[MAX_LIGHTS];    // LUT row of rho(lambda, T_s) B(lambda, T_light)
uniform int u_row_light[MAX_LIGHTS];        // LUT row of B(lambda, T_light)
uniform int u_row_emission;                 // LUT row of B(lambda, T_s)
uniform vec4 u_phong;                       // (ambient, diffuse, specular, shininess)
uniform float u_emission;
uniform int u_wireframe;
uniform int u_output_ids;    // 1: write (object index, triangle index) instead of colour
uniform int u_object_index;
uniform float u_max_fragment_error;  // px: fragments drawn farther from their true place are
                                     // flat sub-triangles that wrap around the camera
uniform vec3 u_wireframe_color;

void main() {
    vec4 Qe = camera_frame(v_q);
    vec4 true_clip = clip_from_camera_frame(Qe.xyz);
    if (true_clip.w <= 0.0) {
        discard;  // the interpolated point is really behind the camera
    }
    vec2 true_px = pixel_from_clip(true_clip);
    vec2 frag_px = vec2(gl_FragCoord.x, u_viewport.y - gl_FragCoord.y);
    if (distance(true_px, frag_px) > u_max_fragment_error) {
        discard;
    }
    if (u_output_ids != 0) {
        frag_color = vec4(float(u_object_index), float(v_triangle), 0.0, 1.0);
        return;
    }
    if (u_wireframe != 0) {
        frag_color = vec4(u_wireframe_color, 1.0);
        return;
    }
    vec3 n = normalize(v_normal);
    vec3 v = -normalize(v_q);  // towards the camera's position at t^
    if (dot(n, v) < 0.0) {
        n = -n;  // seen from behind: shade the side that faces the camera
    }
    float log_eta = log(Qe.w);
    vec3 xyz = vec3(0.0);
    for (int l = 0; l < u_n_lights; ++l) {
        vec3 L = u_light_to[l];
        float ndl = dot(n, L);
        float diffuse = u_phong.x + u_phong.y * max(ndl, 0.0);
        float specular = 0.0;
        if (ndl > 0.0) {
            float rdv = max(dot(reflect(-L, n), v), 0.0);
            specular = u_phong.z * (u_phong.w > 0.0 ? pow(rdv, u_phong.w) : 1.0);
        }
        xyz += u_light_intensity[l] * (diffuse * doppler_xyz(u_row_reflected[l], log_eta)
                                       + specular * doppler_xyz(u_row_light[l], log_eta));
    }
    if (u_emission > 0.0) {
        xyz += u_emission * doppler_xyz(u_row_emission, log_eta);
    }
    vec3 rgb = u_xyz_to_rgb * xyz;
    if (any(isnan(rgb)) || any(isinf(rgb))) {
        rgb = vec3(0.0);  // never reached for finite input; NaN must not reach a pixel
    }
    frag_color = vec4(rgb, 1.0);
}
