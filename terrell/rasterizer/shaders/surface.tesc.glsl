#version 450
// Tessellation control: the factors come from compute shader (2).
layout(vertices = 3) out;

in vec3 vc_position[];
in vec3 vc_normal[];
in float vc_delay[];
in int vc_triangle[];
#ifdef ALBEDO_BASIS
in vec3 vc_albedo[];
in vec3 vc_uv[];
out vec3 tc_albedo[];
out vec3 tc_uv[];
#endif
out vec3 tc_position[];
out vec3 tc_normal[];
out float tc_delay[];
patch out int tc_triangle;

layout(std430, binding = 3) readonly buffer Factors { vec4 factors[]; };

void main() {
    tc_position[gl_InvocationID] = vc_position[gl_InvocationID];
    tc_normal[gl_InvocationID] = vc_normal[gl_InvocationID];
    tc_delay[gl_InvocationID] = vc_delay[gl_InvocationID];
#ifdef ALBEDO_BASIS
    tc_albedo[gl_InvocationID] = vc_albedo[gl_InvocationID];
    tc_uv[gl_InvocationID] = vc_uv[gl_InvocationID];
#endif
    if (gl_InvocationID == 0) {
        tc_triangle = vc_triangle[0];
        vec4 f = factors[vc_triangle[0]];
        gl_TessLevelOuter[0] = f.x;
        gl_TessLevelOuter[1] = f.y;
        gl_TessLevelOuter[2] = f.z;
        gl_TessLevelInner[0] = f.w;
    }
}
