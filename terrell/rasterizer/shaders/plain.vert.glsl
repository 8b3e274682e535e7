#version 450
// The non-relativistic baseline: an ordinary model-view-projection transform.
in vec3 in_position;
in vec3 in_normal;
out vec3 v_to_camera;  // world frame, surface -> camera
out vec3 v_normal;

uniform mat4 u_mvp;         // M_proj * M_view * M_model, camera at the origin of view space
uniform mat3 u_rotation;    // object orientation (object frame -> world frame)
uniform vec3 u_offset;      // object position - camera position

void main() {
    v_to_camera = -(u_offset + u_rotation * in_position);
    v_normal = u_rotation * in_normal;
    gl_Position = u_mvp * vec4(in_position, 1.0);
}
