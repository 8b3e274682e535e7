// What compute shader (1) writes per vertex (project_vertices.comp.glsl): three texel arrays
// (texel_arrays.glsl; rasterizer/gpu_mesh.py), read by compute shader (2) and the vertex
// stages through projected_at.
struct Projected {
    vec4 clip;   // R (eq 6); w < 0 where the retarded time did not converge
    vec4 extra;  // (eta, delay t^ - t, iterations, converged)
    vec4 rel;    // (h(t) - f(t^), 0): the emission point relative to the camera event
};
// An object's vertices start at element u_vertex_base: all objects share the arrays
// (rasterizer/gpu_mesh.py, WorkArrays).
uniform uint u_vertex_base;
#ifndef PROJECTED_WRITER
layout(binding = 14) uniform sampler2D u_projected_clip;
layout(binding = 15) uniform sampler2D u_projected_extra;
layout(binding = 16) uniform sampler2D u_projected_rel;

Projected projected_at(uint vertex) {
    Projected p;
    p.clip = FETCH(u_projected_clip, u_vertex_base + vertex);
    p.extra = FETCH(u_projected_extra, u_vertex_base + vertex);
    p.rel = FETCH(u_projected_rel, u_vertex_base + vertex);
    return p;
}
#endif
