#version 450
// Patch corners, fetched from the mesh buffers: a non-indexed draw of 3 corners per triangle,
// so the triangle index is gl_VertexID / 3 (Mesa's llvmpipe numbers gl_PrimitiveID wrongly
// for indexed patch draws). Projection happens after tessellation, in the object frame.
layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
struct Projected {
    vec4 clip;
    vec4 extra;  // (eta, delay, iterations, converged)
    vec4 rel;
};
layout(std430, binding = 1) readonly buffer ProjectedVertices { Projected projected[]; };
layout(std430, binding = 2) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = 4) readonly buffer Normals { vec4 normals[]; };

out vec3 vc_position;
out vec3 vc_normal;
out float vc_delay;
out int vc_triangle;

void main() {
    uint vertex = triangles[gl_VertexID];
    vc_position = positions[vertex].xyz;
    vc_normal = normals[vertex].xyz;
    vc_delay = projected[vertex].extra.y;
    vc_triangle = gl_VertexID / 3;
}
