#version 450
// Deferred shading of objects at rest seen by a moving camera and of moving objects, spinning
// or accelerated (docs/conventions.md).
// The draws wrote, per sample, either a shaded colour (alpha SHADED: objects shaded in the
// draws, the background, the wireframe) or a record (normal in world axes at emission, in the
// comoving frame; material slot). Such an object needs nothing else: the light reaching a
// pixel centre from the surface left it in the world-frame direction world_direction_seen of
// the pixel's camera-frame direction D, and is seen with eta = doppler_factor_seen(D)
// (E_camera / E_world, whatever moves the source); the fragment stage would use the same (to
// within the tessellation error). The velocity of a moving object's comoving frame at
// emission comes with its material when it moves uniformly (the same at every emission time)
// and, for an accelerated one, per sample from the motion attachment, which its draws wrote
// with the record (motion_at at the point's delay, as the fragment stage shades it).
// This pass shades each pixel's distinct records, then averages its samples as the MSAA
// resolve does. CPU reference of the equations: terrell/physics/light.py
// (doppler_factor_seen, world_direction_seen) and terrell/physics/shading.py.
struct DeferredMaterial {
    vec4 phong;               // (ambient, diffuse, specular, shininess)
    vec4 emission;            // (emission, its LUT row, motion kind 0/1/2, 0)
    vec4 motion;              // kind 1: (velocity beta, 1/gamma); kind 0: (0, 0, 0, 1)
    int rows_reflected[8];    // LUT row of rho B(T_light) per light (MAX_LIGHTS), at rest
    int layers_reflected[8];  // 2-D LUT layer of the reflection per light, moving
};
layout(std430, binding = 16) readonly buffer DeferredMaterials { DeferredMaterial materials[]; };
DeferredMaterial g_material;  // the material of the record being shaded (shading.glsl)

#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "albedo.glsl"
#include "shading.glsl"

#if CONST_SAMPLES > 0
uniform sampler2DMS u_gbuffer;
uniform sampler2DMS u_gbuffer_motion;  // (beta, 1/gamma) of an accelerated object's records
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, s)
#define MOTION_SAMPLE(p, s) texelFetch(u_gbuffer_motion, p, s)
// the samples the driver allocated, which may be more than were asked for (llvmpipe gives 4
// for 2): _Target.allocated_samples
const int N_SAMPLES = CONST_SAMPLES;
#else
uniform sampler2D u_gbuffer;
uniform sampler2D u_gbuffer_motion;
#define GBUFFER_SAMPLE(p, s) texelFetch(u_gbuffer, p, 0)
#define MOTION_SAMPLE(p, s) texelFetch(u_gbuffer_motion, p, 0)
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

// The shading of one record (g_material: its material) whose comoving frame moves with
// motion = (beta, 1/gamma) at emission: linear sRGB, never NaN. A moving object needs only this
// velocity besides what one at rest needs: its comoving-frame normal is the record's, and the
// camera's Doppler factor of the pixel's light depends on the direction alone
// (eta = doppler_factor_seen(D) for any source).
vec3 shade_record(vec4 record, vec4 motion, vec3 to_camera, float eta) {
    vec3 xyz;
#if CONST_DEFERRED_MOVING == 0
    xyz = rest_surface_xyz(record.xyz, to_camera, log(eta), 0.0);
#elif CONST_DEFERRED_REST == 0
    xyz = moving_surface_xyz(record.xyz, to_camera, eta, motion.xyz, motion.w, 1.0);
#else
    if (g_material.emission.z != 0.0) {
        xyz = moving_surface_xyz(record.xyz, to_camera, eta, motion.xyz, motion.w, 1.0);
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
#if CONST_DEFERRED_ACCELERATED == 1
    vec4 g_m[N_SAMPLES];  // the motion attachment: meaningful for accelerated records only
#endif
    vec3 sum = vec3(0.0);
    uint todo = 0u;
    for (int s = 0; s < N_SAMPLES; ++s) {
        g_s[s] = GBUFFER_SAMPLE(pixel, s);
#if CONST_DEFERRED_ACCELERATED == 1
        g_m[s] = MOTION_SAMPLE(pixel, s);
#endif
        bool shaded = g_s[s].w < 0.0;
        sum += shaded ? g_s[s].xyz : vec3(0.0);
        todo |= shaded ? 0u : 1u << uint(s);
    }
    while (todo != 0u) {
        int first = findLSB(todo);
        vec4 g = GBUFFER_SAMPLE(pixel, first);
        g_material = materials[max(int(g.w), 0)];  // a shaded sample is weighted 0
        vec4 motion = g_material.motion;
#if CONST_DEFERRED_ACCELERATED == 1
        // an accelerated object's records are alike only with the same velocity, bit for bit
        // (the samples of one fragment): its neighbouring points' differ
        bool accelerated = g_material.emission.z == 2.0;
        motion = accelerated ? MOTION_SAMPLE(pixel, first) : motion;
#endif
        float weight = 0.0;
        for (int t = 0; t < N_SAMPLES; ++t) {
            bool same = ((todo >> uint(t)) & 1u) != 0u && same_record(g_s[t], g);
#if CONST_DEFERRED_ACCELERATED == 1
            same = same && (!accelerated || all(equal(g_m[t], motion)));
#endif
            weight += same ? 1.0 : 0.0;
            todo &= same ? ~(1u << uint(t)) : ~0u;
        }
        sum += weight * shade_record(g, motion, to_camera, eta);
    }
    frag_color = vec4(sum / float(N_SAMPLES), 1.0);
}
