#version 450
// Tessellation evaluation (the paper's post-tessellation vertex shader): each new vertex is
// interpolated in the object frame, then projected relativistically (eq 3-8).
#include "relativity.glsl"
#include "object.glsl"

layout(triangles, equal_spacing, ccw) in;

in vec3 tc_position[];
in vec3 tc_normal[];
patch in int tc_triangle;
out vec3 v_q;       // position relative to the camera, world frame, at t^ (eq 3)
out vec3 v_normal;  // world frame
flat out int v_triangle;  // index of the mesh triangle (the patch)

uniform float u_depth_scale;  // 1, or slightly above 1 to pull the wireframe overlay forward

void main() {
    vec3 b = gl_TessCoord;
    precise vec3 P = b.x * tc_position[0] + b.y * tc_position[1] + b.z * tc_position[2];
    vec3 N = b.x * tc_normal[0] + b.y * tc_normal[1] + b.z * tc_normal[2];
    vec3 q = relative_position(P);
    v_q = q;
    v_triangle = tc_triangle;
    v_normal = u_rotation * N;
    vec4 clip = clip_from_camera_frame(camera_frame(q).xyz);
    clip.z *= u_depth_scale;
    gl_Position = clip;
}
