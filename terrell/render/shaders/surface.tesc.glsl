#version 450
// Tessellation control: the factors come from compute shader (2).
layout(vertices = 3) out;

in vec3 vc_position[];
in vec3 vc_normal[];
out vec3 tc_position[];
out vec3 tc_normal[];

layout(std430, binding = 3) readonly buffer Factors { vec4 factors[]; };
uniform uint u_first_triangle;

void main() {
    tc_position[gl_InvocationID] = vc_position[gl_InvocationID];
    tc_normal[gl_InvocationID] = vc_normal[gl_InvocationID];
    if (gl_InvocationID == 0) {
        vec4 f = factors[u_first_triangle + uint(gl_PrimitiveID)];
        gl_TessLevelOuter[0] = f.x;
        gl_TessLevelOuter[1] = f.y;
        gl_TessLevelOuter[2] = f.z;
        gl_TessLevelInner[0] = f.w;
    }
}
