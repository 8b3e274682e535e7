// What compute shader (1) writes per vertex (project_vertices.comp.glsl), read by compute
// shader (2) and the vertex stages; std430, 48 bytes (rasterizer/gpu_mesh.py: GPUMesh.projected).
struct Projected {
    vec4 clip;   // R (eq 6); w < 0 where the retarded time did not converge
    vec4 extra;  // (eta, delay t^ - t, iterations, converged)
    vec4 rel;    // (h(t) - f(t^), 0): the emission point relative to the camera event
};
