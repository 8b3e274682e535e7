#version 450
// The environment map behind everything (docs/sky.md): per pixel, the world direction the
// light came from (inverse aberration) and its Doppler factor; the texel's XYZ is shifted
// as its colour temperature's blackbody, XYZ * XYZ_B(eta T) / XYZ_B(T) (effect switches:
// effect_ln_xyz; the measured view: the contracted directions, docs/sky.md).
// CPU reference: terrell/physics/sky.py (pixel_directions, equirectangular_uv,
// shifted_map_xyz).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "spectral.glsl"

uniform sampler2D u_map;     // (X, Y, Z, ln(T / T_ref)) per texel, mip-mapped
uniform int u_row;           // Doppler-table row of the T_ref blackbody
uniform float u_brightness;  // sky.map_brightness
uniform vec4 u_contraction;  // measured view: (n, 1/gamma) of the camera's motion; else 1/gamma = 1
out vec4 frag_color;
const float PI = 3.14159265358979;

vec2 map_uv(vec3 k) {
    return vec2(0.5 + atan(k.x, -k.z) / (2.0 * PI), acos(clamp(k.y, -1.0, 1.0)) / PI);
}

void main() {
    vec2 ndc = gl_FragCoord.xy / u_viewport * 2.0 - 1.0;
    vec3 D = normalize(transpose(u_view) * vec3(ndc.x / u_proj.x, ndc.y / u_proj.y, -1.0));
    vec3 k = world_direction_seen(D);
    // measured view (camera at rest here): undo the contraction along n by 1/gamma
    k = normalize(k + (1.0 / u_contraction.w - 1.0) * dot(k, u_contraction.xyz) * u_contraction.xyz);
    float eta = doppler_factor_seen(D);
    vec2 uv = map_uv(k);
    vec2 dx = dFdx(uv);
    vec2 dy = dFdy(uv);
    dx.x -= round(dx.x);  // across the seam u = 0 | 1 the footprint is small, not the width
    dy.x -= round(dy.x);
    vec4 texel = textureGrad(u_map, uv, dx, dy);
    // ln of the blackbody's shift XYZ_B(eta T) / XYZ_B(T), with the effect switches as every
    // emitter's (spectral.glsl: effect_ln_xyz against the texel itself, gain eta^4): the
    // texel's own Y is kept exactly without the searchlight
    float log_eta = log(eta);
    vec3 ln_shift = doppler_ln_xyz(u_row, log_eta + texel.w) - doppler_ln_xyz(u_row, texel.w);
    vec3 xyz = texel.xyz * exp(min(effect_ln_xyz(ln_shift, vec3(0.0), 4.0 * log_eta), vec3(80.0)));
    frag_color = vec4(u_xyz_to_rgb * (xyz * u_brightness), 0.0);
}
