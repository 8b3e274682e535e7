#version 450
// A star spread over the 2 x 2 pixels around it with tent weights (1 - |dx|)(1 - |dy|), which
// add up to 1: its flux is kept exactly and it stays a sharp point (drawn with point size 2,
// multisampling off, added to the pixel; terrell/physics/sky.py: splat_stars).
uniform vec2 u_viewport;
flat in vec3 v_rgb;
flat in vec2 v_px;
out vec4 frag_color;

void main() {
    vec2 p = vec2(gl_FragCoord.x, u_viewport.y - gl_FragCoord.y);
    vec2 w = max(vec2(1.0) - abs(p - v_px), vec2(0.0));
    frag_color = vec4(v_rgb * (w.x * w.y), 0.0);  // alpha: kept by the blend function
}
