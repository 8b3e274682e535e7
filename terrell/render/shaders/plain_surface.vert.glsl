#version 450
// The plain path of the relativistic pipeline: triangles whose tessellation factors are all 1
// skip the tessellator (on llvmpipe even a pass-through tessellation costs several times a
// plain draw). Their corners were projected once by compute shader (1); this stage only
// fetches the results (and, for Gouraud shading, shades the corner).
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "shading.glsl"

layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
struct Projected {
    vec4 clip;
    vec4 extra;  // (eta, delay, iterations, converged)
    vec4 rel;    // emission point relative to the camera event
};
layout(std430, binding = 1) readonly buffer ProjectedVertices { Projected projected[]; };
layout(std430, binding = 4) readonly buffer Normals { vec4 normals[]; };

out vec3 v_q;
out vec3 v_normal;
out float v_delay;
out vec3 v_xyz;
out float v_valid;
flat out int v_triangle;

uniform float u_depth_scale;

void main() {
    // An indexed draw of the plain triangles' corners (elements written by compute shader (2)),
    // so shared corners run this stage once (post-transform cache); the fragment stage finds
    // the triangle from gl_PrimitiveID.
    uint vertex = uint(gl_VertexID);
    Projected p = projected[vertex];
    v_q = p.rel.xyz;
    v_normal = normals[vertex].xyz;
    v_delay = p.extra.y;
    v_valid = p.extra.w;
    v_triangle = -1;
    v_xyz = u_gouraud != 0 ? surface_xyz(v_q, v_normal, v_delay) : vec3(0.0);
    vec4 clip = p.clip;
    clip.z *= u_depth_scale;
    gl_Position = clip;
}
