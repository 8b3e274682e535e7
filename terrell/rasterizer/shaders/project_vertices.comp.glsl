#version 450
// Compute shader (1) of the paper: once per vertex, the retarded time (eq 14, 15; moving
// objects only) and the projection (eq 3-7).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "mesh_bases.glsl"

layout(local_size_x = 64) in;

layout(binding = 8) uniform sampler2D u_positions;  // texel arrays (texel_arrays.glsl)
#define PROJECTED_WRITER
#include "projected.glsl"
layout(rgba32f, binding = 0) uniform writeonly image2D u_out_clip;
layout(rgba32f, binding = 1) uniform writeonly image2D u_out_extra;
layout(rgba32f, binding = 2) uniform writeonly image2D u_out_rel;
// (last, before last) per vertex; an object's from u_history_base on (rasterizer/moving.py)
layout(std430, binding = 5) buffer DelayHistory { vec2 history[]; };
uniform uint u_history_base;
// per object (u_counter_slot): iterations, unconverged, largest iterations, unused
layout(std430, binding = 6) buffer Counters { uint counters[]; };

uniform uint u_count;
uniform int u_counter_slot;     // this object's four counters in Counters
uniform int u_initial_guess;    // 0 current (t^), 1 previous frame, 2 extrapolate from two
uniform int u_history_frames;   // how many earlier frames the history holds (0, 1, 2)
uniform float u_since_last;     // t^ - t^_last
uniform float u_extrapolation;  // (t^ - t^_last) / (t^_last - t^_before_last)
uniform int u_history_shift;    // 1: this is a new frame; 0: the same frame again

void main() {
    uint i = OBJECT_INVOCATION;  // this object's vertex (object_records.py)
    if (i >= u_count) {
        return;
    }
    vec3 P = FETCH(u_positions, u_mesh_vertex_base + i).xyz;
    vec3 r;
    float d = 0.0;
    int iterations = 0;
    bool converged = true;
    if (u_motion_kind == 0) {
        r = relative_position(P);
        d = length(r);
    } else {
        vec2 h = history[u_history_base + i];
        float d0 = 0.0;  // guess (1): t = t^
        if (u_initial_guess == 1 && u_history_frames >= 1) {
            d0 = h.x + u_since_last;  // guess (2): last frame's emission time
        } else if (u_initial_guess == 2 && u_history_frames >= 2) {
            d0 = h.x + (h.x - h.y) * u_extrapolation;  // guess (3): linear extrapolation
        } else if (u_initial_guess == 2 && u_history_frames == 1) {
            d0 = h.x + u_since_last;
        }
        d = retarded_delay(P, d0, iterations, converged, r);
        history[u_history_base + i] = u_history_shift != 0 ? vec2(d, h.x) : vec2(d, h.y);
        uint slot = 4u * uint(u_counter_slot);
        atomicAdd(counters[slot], uint(iterations));
        atomicMax(counters[slot + 2u], uint(iterations));
        if (!converged) {
            atomicAdd(counters[slot + 1u], 1u);
        }
    }
    vec4 Qe = camera_frame(r);
    vec4 clip = clip_from_camera_frame(Qe.xyz);
    STORE(u_out_clip, u_vertex_base + i, converged ? clip : vec4(0.0, 0.0, 0.0, -1.0));
    STORE(u_out_extra, u_vertex_base + i, vec4(Qe.w, d, float(iterations), converged ? 1.0 : 0.0));
    STORE(u_out_rel, u_vertex_base + i, vec4(r, 0.0));
}
