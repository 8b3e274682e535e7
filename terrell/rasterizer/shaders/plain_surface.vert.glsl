#version 450
// The plain path of the relativistic pipeline: triangles whose tessellation factors are all 1
// skip the tessellator (on llvmpipe even a pass-through tessellation costs several times a
// plain draw). Their corners were projected once by compute shader (1); this stage only
// fetches the results (and, for Gouraud shading, shades the corner).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "albedo.glsl"
#include "shading.glsl"

#include "projected.glsl"
#include "mesh_bases.glsl"
layout(binding = 9) uniform sampler2D u_normals;  // a texel array (texel_arrays.glsl)

out vec3 v_q;
out vec3 v_seen;  // camera-frame apparent position: interpolated, it points through the pixel
out vec3 v_normal;
out float v_delay;
out vec3 v_xyz;
out float v_valid;
flat out int v_triangle;
#ifdef ALBEDO_BASIS
out vec3 v_albedo;
out vec3 v_uv;
#endif

uniform float u_depth_scale;
#ifdef CONST_u_direct
const int u_direct = CONST_u_direct;
#else
uniform int u_direct;  // 1: camera and object at rest, the mesh drawn directly (no compute pass)
#endif
#if defined(CONST_u_direct) && CONST_u_direct == 1
in vec3 in_position;  // the direct path reads the mesh as vertex attributes
in vec3 in_normal;
#else
const vec3 in_position = vec3(0.0);
const vec3 in_normal = vec3(0.0);
#endif

void main() {
    // An indexed draw of the plain triangles' corners (elements written by compute shader (2)),
    // so shared corners run this stage once (post-transform cache); the fragment stage finds
    // the triangle from gl_PrimitiveID.
    uint vertex = uint(gl_VertexID);
#ifdef ALBEDO_BASIS
    // indexed draws (the split's elements, or the mesh's own triangles): the mesh vertex
    v_albedo = albedo_vertices[vertex].color.rgb;
    v_uv = albedo_vertices[vertex].uv.xyz;
#endif
    if (u_direct != 0) {
        // Camera and object at rest: eq 3-7 reduce to the ordinary perspective transform,
        // done here for each vertex of the mesh's own index buffer.
        vec3 q = relative_position(in_position);
        v_q = q;
        v_normal = shading_normal(in_normal);
        v_delay = length(q);
        v_valid = 1.0;
        v_triangle = -1;
        v_xyz = u_gouraud != 0 ? surface_xyz(v_q, v_normal, v_delay) : vec3(0.0);
        v_seen = camera_frame(q).xyz;
        vec4 direct_clip = clip_from_camera_frame(v_seen);
        direct_clip.z *= u_depth_scale;
        gl_Position = direct_clip;
        return;
    }
    Projected p = projected_at(vertex);
    v_q = p.rel.xyz;
    v_normal = shading_normal(FETCH(u_normals, u_mesh_vertex_base + vertex).xyz);
    v_delay = p.extra.y;
    v_valid = p.extra.w;
    v_triangle = -1;
    v_xyz = u_gouraud != 0 ? surface_xyz(v_q, v_normal, v_delay) : vec3(0.0);
    vec4 clip = p.clip;
    v_seen = camera_frame_from_clip(clip);
    clip.z *= u_depth_scale;
    gl_Position = clip;
}
