#version 450
// Patch corners of the triangles that need tessellation (the list compute shader (2) wrote),
// fetched from the mesh's texel arrays: a non-indexed indirect draw of 3 corners per listed triangle
// (Mesa's llvmpipe numbers gl_PrimitiveID wrongly in indexed patch draws, so the triangle
// index travels with the corner). Projection happens after tessellation, in the object frame.
#include "texel_arrays.glsl"
#include "projected.glsl"
#include "mesh_bases.glsl"
// texel arrays (texel_arrays.glsl): vertices, their normals, each triangle's corners
layout(binding = 8) uniform sampler2D u_positions;
layout(binding = 9) uniform sampler2D u_normals;
layout(binding = 10) uniform usampler2D u_corners;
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
    uint vertex = FETCH(u_corners, u_mesh_triangle_base + triangle)[gl_VertexID % 3];
    vc_position = FETCH(u_positions, u_mesh_vertex_base + vertex).xyz;
    vc_normal = FETCH(u_normals, u_mesh_vertex_base + vertex).xyz;
    vc_delay = FETCH(u_projected_extra, u_vertex_base + vertex).y;
    vc_triangle = int(triangle);
#ifdef ALBEDO_BASIS
    vc_albedo = albedo_vertices[vertex].color.rgb;
    vc_uv = albedo_vertices[vertex].uv.xyz;
#endif
}
