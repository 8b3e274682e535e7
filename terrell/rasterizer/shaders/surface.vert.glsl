#version 450
// Patch corners of the triangles that need tessellation (the list compute shader (2) wrote),
// fetched from the mesh buffers: a non-indexed indirect draw of 3 corners per listed triangle
// (Mesa's llvmpipe numbers gl_PrimitiveID wrongly in indexed patch draws, so the triangle
// index travels with the corner). Projection happens after tessellation, in the object frame.
layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
#include "projected.glsl"
layout(std430, binding = 1) readonly buffer ProjectedVertices { Projected projected[]; };
layout(std430, binding = 2) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = 4) readonly buffer Normals { vec4 normals[]; };
layout(std430, binding = 8) readonly buffer TessList { uint tess_list[]; };
#include "albedo.glsl"

out vec3 vc_position;
out vec3 vc_normal;
out float vc_delay;
out int vc_triangle;
#ifdef ALBEDO_BASIS
out vec3 vc_albedo;
out vec3 vc_uv;
#endif

void main() {
    uint triangle = tess_list[gl_VertexID / 3];
    uint vertex = triangles[3u * triangle + uint(gl_VertexID % 3)];
    vc_position = positions[vertex].xyz;
    vc_normal = normals[vertex].xyz;
    vc_delay = projected[vertex].extra.y;
    vc_triangle = int(triangle);
#ifdef ALBEDO_BASIS
    vc_albedo = albedo_vertices[vertex].color.rgb;
    vc_uv = albedo_vertices[vertex].uv.xyz;
#endif
}
