#version 450
// Patch corners pass through in the object frame; projection happens after tessellation.
in vec3 in_position;
in vec3 in_normal;
out vec3 vc_position;
out vec3 vc_normal;

void main() {
    vc_position = in_position;
    vc_normal = in_normal;
}
