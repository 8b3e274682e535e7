#version 450
// Tessellation evaluation (the paper's post-tessellation vertex shader): each new vertex is
// interpolated in the object frame; a moving object's vertex gets its own retarded time,
// started from the corners' interpolated ones; then it is projected relativistically (eq 3-8).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "albedo.glsl"
#include "shading.glsl"

layout(triangles, equal_spacing, ccw) in;

in vec3 tc_position[];
in vec3 tc_normal[];
in float tc_delay[];
patch in int tc_triangle;
#ifdef ALBEDO_BASIS
in vec3 tc_albedo[];
in vec3 tc_uv[];
out vec3 v_albedo;  // vertex colour and (u, v, textured), interpolated in the object frame
out vec3 v_uv;
#endif
out vec3 v_q;              // emission point relative to the camera event (eq 3; world frame)
out vec3 v_seen;           // its camera-frame apparent position Q (eq 5)
out vec3 v_normal;         // shading_normal: world axes at rest, object frame if moving
out float v_delay;         // t^ - t, the light-travel delay of this point
out vec3 v_xyz;            // Gouraud: received XYZ at this vertex
out float v_valid;         // 0 where this vertex's retarded time did not converge
flat out int v_triangle;   // index of the mesh triangle (the patch)


uniform float u_depth_scale;  // 1, or slightly above 1 to pull the wireframe overlay forward

void main() {
    vec3 b = gl_TessCoord;
    precise vec3 P = b.x * tc_position[0] + b.y * tc_position[1] + b.z * tc_position[2];
    vec3 N = shading_normal(b.x * tc_normal[0] + b.y * tc_normal[1] + b.z * tc_normal[2]);
    float d = b.x * tc_delay[0] + b.y * tc_delay[1] + b.z * tc_delay[2];
    vec3 q;
    bool converged = true;
    if (u_motion_kind == 0) {
        q = relative_position(P);
        d = length(q);
    } else {
        int iterations;
        d = retarded_delay(P, d, iterations, converged, q);
    }
    v_valid = converged ? 1.0 : 0.0;
    v_xyz = u_gouraud != 0 ? surface_xyz(q, N, d) : vec3(0.0);
    v_q = q;
    v_normal = N;
    v_delay = d;
    v_triangle = tc_triangle;
#ifdef ALBEDO_BASIS
    v_albedo = b.x * tc_albedo[0] + b.y * tc_albedo[1] + b.z * tc_albedo[2];
    v_uv = b.x * tc_uv[0] + b.y * tc_uv[1] + b.z * tc_uv[2];
#endif
    v_seen = camera_frame(q).xyz;
    vec4 clip = clip_from_camera_frame(v_seen);
    clip.z *= u_depth_scale;
    gl_Position = clip;
}
