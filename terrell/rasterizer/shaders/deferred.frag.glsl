#version 450
// Deferred shading of objects at rest seen by a moving camera and of objects in uniform motion
// without spin (docs/conventions.md).
// The draws wrote, per sample, either a shaded colour (alpha SHADED: other moving objects, the
// background, the wireframe) or a record (world-frame normal, material slot). Such an object
// needs nothing else: the light reaching a pixel centre from the surface left it in the
// world-frame direction world_direction_seen of the pixel's camera-frame direction D, and is
// seen with eta = doppler_factor_seen(D) (E_camera / E_world, whatever moves the source); the
// fragment stage would use the same (to within the tessellation error). A moving object's
// velocity, the same at every emission time, comes with its material.
// This pass shades each pixel's distinct records, then averages its samples as the MSAA
// resolve does. CPU reference of the equations: terrell/physics/light.py
// (doppler_factor_seen, world_direction_seen) and terrell/physics/shading.py.
struct DeferredMaterial {
    vec4 phong;               // (ambient, diffuse, specular, shininess)
    vec4 emission;            // (emission, its LUT row, 0, 0)
    vec4 motion;              // (velocity beta, 1/gamma): (0, 0, 0, 1) at rest
    int rows_reflected[8];    // LUT row of rho B(T_light) per light (MAX_LIGHTS), at rest
    int layers_reflected[8];  // 2-D LUT layer of the reflection per light, moving
};
layout(std430, binding = 16) readonly buffer DeferredMaterials { DeferredMaterial materials[]; };
DeferredMaterial g_material;  // the material of the record being shaded (shading.glsl)

#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "albedo.glsl"
#include "shading.glsl"

#if CONST_SAMPLES > 0
uniform sampler2DMS u_gbuffer;
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, s)
// the samples the driver allocated, which may be more than were asked for (llvmpipe gives 4
// for 2): _Target.allocated_samples
const int N_SAMPLES = CONST_SAMPLES;
#else
uniform sampler2D u_gbuffer;
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, 0)
const int N_SAMPLES = 1;
#endif
out vec4 frag_color;

uniform float u_record_merge;  // tolerances.DEFERRED_NORMAL_MERGE

// Whether two samples' records shade alike: the same material and normals that agree to
// u_record_merge of their largest component (flat faces give normals that differ only by
// rounding; a smooth mesh's neighbouring triangles disagree by more and are shaded apart).
bool same_record(vec4 a, vec4 b) {
    vec3 d = abs(a.xyz - b.xyz);
    vec3 m = abs(b.xyz);
    return a.w == b.w && max(d.x, max(d.y, d.z)) <= u_record_merge * max(m.x, max(m.y, m.z));
}

// The shading of one record: linear sRGB, never NaN. An object in uniform motion (without
// spin) needs only its velocity besides what one at rest needs: its comoving-frame normal is
// the record's, and the camera's Doppler factor of the pixel's light depends on the
// direction alone (eta = doppler_factor_seen(D) for any source).
vec3 shade_record(vec4 record, vec3 to_camera, float eta) {
    g_material = materials[max(int(record.w), 0)];  // a shaded sample is weighted 0
    vec3 xyz;
#if CONST_DEFERRED_MOVING == 0
    xyz = rest_surface_xyz(record.xyz, to_camera, log(eta), 0.0);
#elif CONST_DEFERRED_REST == 0
    xyz = moving_surface_xyz(record.xyz, to_camera, eta, g_material.motion.xyz,
                             g_material.motion.w, 1.0);
#else
    if (g_material.motion.w < 1.0) {
        xyz = moving_surface_xyz(record.xyz, to_camera, eta, g_material.motion.xyz,
                                 g_material.motion.w, 1.0);
    } else {
        xyz = rest_surface_xyz(record.xyz, to_camera, log(eta), 0.0);
    }
#endif
    vec3 rgb = u_xyz_to_rgb * xyz;
    return any(isnan(rgb)) || any(isinf(rgb)) ? vec3(0.0) : rgb;  // NaN must not reach a pixel
}

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    vec2 ndc = 2.0 * gl_FragCoord.xy / u_viewport - 1.0;  // GL rows: y up
    vec3 D = normalize(camera_frame_from_clip(vec4(ndc, 0.0, 1.0)));
    vec3 to_camera = -world_direction_seen(D);
    float eta = doppler_factor_seen(D);
    // The samples of one triangle carry the same record (the fragment stage runs once per
    // pixel). Shaded samples are summed; those with records are marked in `todo` and shaded
    // by a loop, once per distinct record with its count. (llvmpipe runs SIMD lanes under
    // masks and pays for both sides of an if, but leaves a loop as soon as no lane goes on:
    // a block of pixels without records never enters it. g_s is only indexed by constants
    // (the loops over samples unroll), which keeps it in registers.)
    vec4 g_s[N_SAMPLES];
    vec3 sum = vec3(0.0);
    uint todo = 0u;
    for (int s = 0; s < N_SAMPLES; ++s) {
        g_s[s] = GBUFFER_SAMPLE(pixel, s);
        bool shaded = g_s[s].w < 0.0;
        sum += shaded ? g_s[s].xyz : vec3(0.0);
        todo |= shaded ? 0u : 1u << uint(s);
    }
    while (todo != 0u) {
        vec4 g = GBUFFER_SAMPLE(pixel, findLSB(todo));
        float weight = 0.0;
        for (int t = 0; t < N_SAMPLES; ++t) {
            bool same = ((todo >> uint(t)) & 1u) != 0u && same_record(g_s[t], g);
            weight += same ? 1.0 : 0.0;
            todo &= same ? ~(1u << uint(t)) : ~0u;
        }
        sum += weight * shade_record(g, to_camera, eta);
    }
    frag_color = vec4(sum / float(N_SAMPLES), 1.0);
}
