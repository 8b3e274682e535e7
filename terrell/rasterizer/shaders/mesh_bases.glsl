// Where an object's mesh lies in the mesh arrays every mesh shares (rasterizer/gpu_mesh.py,
// MeshArrays): its first vertex, triangle and edge. The indices stored in the arrays
// (corners, edges, faces) are the mesh's own.
uniform uint u_mesh_vertex_base;
uniform uint u_mesh_triangle_base;
uniform uint u_mesh_edge_base;
