#version 450
// Deferred shading of objects at rest seen by a moving camera (docs/conventions.md).
// The draws wrote, per sample, either a shaded colour (alpha SHADED: moving objects, the
// background, the wireframe) or a record (world-frame normal, material slot) of an object at
// rest. An object at rest needs nothing else: the light reaching a pixel centre from the
// surface left it in the world-frame direction world_direction_seen of the pixel's
// camera-frame direction D, and is seen with eta = doppler_factor_seen(D); the fragment stage
// would use the same eta and (to within the tessellation error) the same view vector.
// This pass shades each pixel's distinct records, then averages its samples as the MSAA
// resolve does. CPU reference of the equations: terrell/physics/light.py
// (doppler_factor_seen, world_direction_seen) and terrell/physics/shading.py.
struct DeferredMaterial {
    vec4 phong;               // (ambient, diffuse, specular, shininess)
    vec4 emission;            // (emission, its LUT row, 0, 0)
    int rows_reflected[8];    // LUT row of rho B(T_light) per light (MAX_LIGHTS)
};
layout(std430, binding = 16) readonly buffer DeferredMaterials { DeferredMaterial materials[]; };
DeferredMaterial g_material;  // the material of the record being shaded (shading.glsl)

#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "shading.glsl"

#if CONST_SAMPLES > 0
uniform sampler2DMS u_gbuffer;
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, s)
const int N_SAMPLES = CONST_SAMPLES;
#else
uniform sampler2D u_gbuffer;
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, 0)
const int N_SAMPLES = 1;
#endif
out vec4 frag_color;

// The shading of one record: linear sRGB, never NaN.
vec3 shade_record(vec4 record, vec3 to_camera, float log_eta) {
    g_material = materials[int(record.w)];
    vec3 rgb = u_xyz_to_rgb * rest_surface_xyz(record.xyz, to_camera, log_eta, 0.0);
    return any(isnan(rgb)) || any(isinf(rgb)) ? vec3(0.0) : rgb;  // NaN must not reach a pixel
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec2 ndc = 2.0 * gl_FragCoord.xy / u_viewport - 1.0;  // GL rows: y up
    vec3 D = normalize(camera_frame_from_clip(vec4(ndc, 0.0, 1.0)));
    vec3 to_camera = -world_direction_seen(D);
    float log_eta = log(doppler_factor_seen(D));
    // The samples of one triangle carry the same record (the fragment stage runs once per
    // pixel): gather the pixel's distinct records with their sample counts (records[k],
    // weights[k], k < n), adding the shaded samples up at once.
    vec3 sum = vec3(0.0);
    vec4 records[N_SAMPLES];
    float weights[N_SAMPLES];
    int n = 0;
    for (int s = 0; s < N_SAMPLES; ++s) {
        vec4 g = GBUFFER_SAMPLE(pixel, s);
        if (g.w < 0.0) {
            sum += g.xyz;
            continue;
        }
        bool seen = false;
        for (int k = 0; k < s; ++k) {
            if (k < n && records[k] == g) {
                weights[k] += 1.0;
                seen = true;
            }
        }
        if (!seen) {
            records[n] = g;
            weights[n] = 1.0;
            n += 1;
        }
    }
    // Shade each distinct record once. A loop with a varying count: SIMD lanes (llvmpipe)
    // pay for the largest count among them, not for every sample, as they would in an if.
    for (int k = 0; k < n; ++k) {
        sum += weights[k] * shade_record(records[k], to_camera, log_eta);
    }
    frag_color = vec4(sum / float(N_SAMPLES), 1.0);
}
