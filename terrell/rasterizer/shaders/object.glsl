// Placement of an object at rest in the world frame (PAPER.md eq 3): q = p + R P - f(t^).
uniform vec3 u_offset;    // p - f(t^), formed in float64 on the CPU
uniform mat3 u_rotation;  // object orientation R (object frame -> world frame)

vec3 relative_position(vec3 P) {
    return u_offset + u_rotation * P;
}
