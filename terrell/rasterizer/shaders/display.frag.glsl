#version 450
// The viewer's display pass: a rendered frame (linear scene-referred sRGB) tone mapped and
// sRGB encoded into the window. The CPU twin is terrell.image.tone_map and srgb_encode (a
// hue-preserving curve on luminance; tests/test_viewer.py holds this shader to it). The
// curve itself, display luminance Y_d of scene luminance Y, is a table made from
// terrell.image.tone_map of grey pixels (terrell/rasterizer/display.py), in ln Y.
uniform sampler2D u_image;
uniform vec2 u_viewport_origin;  // window pixels of the image's lower-left corner
uniform vec2 u_viewport_size;    // window pixels the image covers
uniform float u_exposure_scale;  // 2^exposure
uniform vec3 u_luminance;        // terrell.image.LUMINANCE_WEIGHTS
uniform sampler2D u_curve;       // (n, 1) R32F: Y_d at ln Y = u_curve_range.x + i * step
uniform vec3 u_curve_range;      // ln Y of the first sample, step, n - 1

layout(std430, binding = 20) buffer NonFinite { uint non_finite; };

out vec4 frag_color;

float tone_curve(float y) {
    float x = (log(y) - u_curve_range.x) / u_curve_range.y;
    if (x <= 0.0) {  // below the table: proportional to Y (black on any display there)
        return texelFetch(u_curve, ivec2(0, 0), 0).r * y / exp(u_curve_range.x);
    }
    float last = u_curve_range.z;
    if (x >= last) return texelFetch(u_curve, ivec2(int(last), 0), 0).r;
    int i = int(floor(x));
    float a = texelFetch(u_curve, ivec2(i, 0), 0).r;
    float b = texelFetch(u_curve, ivec2(i + 1, 0), 0).r;
    return mix(a, b, x - float(i));
}

vec3 tone_map(vec3 c) {
    float y = dot(c, u_luminance);
    if (!(y > 0.0)) return vec3(0.0);
    // desaturate negative channels towards (Y, Y, Y), keeping Y
    float s = 1.0;
    for (int k = 0; k < 3; ++k) {
        if (c[k] < 0.0) s = min(s, y / (y - c[k]));
    }
    c = y + s * (c - y);
    c *= tone_curve(y) / y;                       // the curve on luminance
    c /= max(max(c.r, max(c.g, c.b)), 1.0);       // display range, ratios kept
    return clamp(c, 0.0, 1.0);
}

vec3 srgb_encode(vec3 l) {
    l = clamp(l, 0.0, 1.0);
    vec3 power = 1.055 * pow(max(l, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    return mix(power, 12.92 * l, lessThanEqual(l, vec3(0.0031308)));
}

void main() {
    vec2 uv = (gl_FragCoord.xy - u_viewport_origin) / u_viewport_size;
    vec3 c = texture(u_image, uv).rgb * u_exposure_scale;
    if (any(isnan(c)) || any(isinf(c))) {  // never shown: counted, and the viewer warns
        atomicAdd(non_finite, 1u);
        c = vec3(0.0);
    }
    frag_color = vec4(srgb_encode(tone_map(c)), 1.0);
}
