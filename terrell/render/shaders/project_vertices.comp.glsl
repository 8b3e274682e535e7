#version 450
// Compute shader (1) of the paper: eq 3-7 once per vertex.
#include "relativity.glsl"
#include "object.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
struct Projected {
    vec4 clip;   // R (eq 6)
    vec4 extra;  // (eta, 0, 0, 0)
};
layout(std430, binding = 1) writeonly buffer ProjectedVertices { Projected projected[]; };

uniform uint u_count;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= u_count) {
        return;
    }
    vec4 Qe = camera_frame(relative_position(positions[i].xyz));
    projected[i].clip = clip_from_camera_frame(Qe.xyz);
    projected[i].extra = vec4(Qe.w, 0.0, 0.0, 0.0);
}
