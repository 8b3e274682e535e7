#version 450
// Compute shader (2) of the paper: edge tessellation factors from the 6 points of each
// triangle (fig. 2), eq 9-10 ("adaptive") or eq 11 ("outline").
// CPU reference: terrell/physics/projection.py (triangle_tessellation_factors).
#include "relativity.glsl"
#include "object.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Positions { vec4 positions[]; };
struct Projected {
    vec4 clip;
    vec4 extra;
};
layout(std430, binding = 1) readonly buffer ProjectedVertices { Projected projected[]; };
layout(std430, binding = 2) readonly buffer Triangles { uint triangles[]; };
layout(std430, binding = 3) writeonly buffer Factors { vec4 factors[]; };

uniform uint u_count;          // number of triangles
uniform int u_mode;            // 0 off, 1 adaptive (eq 10), 2 outline (eq 11)
uniform float u_max_factor;    // hardware maximum or user cap
uniform float u_front_w;       // w above which a point is in front of the near plane

float edge_factor(vec2 s_minus, vec2 s_mid, vec2 s_plus) {
    vec2 dev = s_mid - 0.5 * (s_plus + s_minus);  // S - S'
    float err = length(dev);                       // eq 9
    if (u_mode == 2) {
        vec2 d = s_plus - s_minus;
        float len = length(d);
        if (len > 0.0) {
            err = abs(d.x * dev.y - d.y * dev.x) / len;  // |S - S''| (eq 11)
        }
    }
    return clamp(ceil(2.0 * sqrt(err)), 1.0, u_max_factor);  // eq 10 / 11
}

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= u_count) {
        return;
    }
    if (u_mode == 0) {
        factors[t] = vec4(1.0);
        return;
    }
    uint idx[3] = uint[3](triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]);
    vec4 c[3];
    bool c_front[3];
    for (int k = 0; k < 3; ++k) {
        c[k] = projected[idx[k]].clip;
        c_front[k] = c[k].w > u_front_w;
    }
    vec4 f = vec4(0.0);
    bool any_front = c_front[0] || c_front[1] || c_front[2];
    for (int e = 0; e < 3; ++e) {
        // outer[e] is the edge between corners e+1 and e+2 (GL convention).
        int a = (e + 1) % 3;
        int b = (e + 2) % 3;
        vec3 P_mid = 0.5 * (positions[idx[a]].xyz + positions[idx[b]].xyz);
        vec4 m = clip_from_camera_frame(camera_frame(relative_position(P_mid)).xyz);
        bool m_front = m.w > u_front_w;
        any_front = any_front || m_front;
        if (c_front[a] && c_front[b] && m_front) {
            f[e] = edge_factor(pixel_from_clip(c[a]), pixel_from_clip(m), pixel_from_clip(c[b]));
        } else {
            f[e] = u_max_factor;  // the edge crosses the near plane: subdivide fully
        }
    }
    f.w = (f.x + f.y + f.z) / 3.0;
    factors[t] = any_front ? f : vec4(0.0);  // all 6 points behind the camera: culled
}
