#version 450
// An overlay image (8-bit sRGB RGBA, straight alpha), blended over the window.
uniform sampler2D u_overlay;
in vec2 v_uv;
out vec4 frag_color;

void main() {
    frag_color = texture(u_overlay, v_uv);
}
