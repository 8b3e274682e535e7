#version 450
// A textured rectangle in window pixels (attribute-less: the corners from gl_VertexID).
uniform vec4 u_rect;       // x, y of the lower-left corner, width, height (window pixels)
uniform vec2 u_window;     // framebuffer size in pixels
out vec2 v_uv;

void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    v_uv = corner;  // the texture holds the image bottom row first
    vec2 pixel = u_rect.xy + corner * u_rect.zw;
    gl_Position = vec4(2.0 * pixel / u_window - 1.0, 0.0, 1.0);
}
