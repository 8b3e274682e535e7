#version 450
// Compute shader (2) of the paper: edge tessellation factors from the 6 points of each
// triangle (fig. 2), eq 9-10 ("adaptive") or eq 11 ("outline"), in two passes: compiled with
// EDGE_PASS, once per edge of the mesh (an edge's factor depends on the edge alone, so the two
// triangles on it share the result: no cracks, and half the work); then once per triangle,
// which gathers its edges, adds the inner factor and splits the draw.
// CPU reference: terrell/physics/projection.py (triangle_tessellation_factors).
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "mesh_bases.glsl"

layout(local_size_x = 64) in;

// The mesh's arrays and compute shader (1)'s results are texel arrays (texel_arrays.glsl):
// the gathers of a pass cost a texel fetch each, not a storage-buffer load.
#include "projected.glsl"
// The edge pass's results: (factor, flags EDGE_*) per edge (rasterizer/gpu_mesh.py,
// mesh_edges), written through an image, read by the triangle pass.
// Per triangle its plane in the object frame (n, n.a) (gpu_mesh.py, face_planes).
layout(binding = 13) uniform sampler2D u_face_planes;
#ifdef EDGE_PASS
layout(binding = 8) uniform sampler2D u_positions;
// Per edge its vertices and its two triangles (the same twice for an edge of one; NO_FACE:
// more than two, or a mesh that is not closed)
layout(binding = 12) uniform usampler2D u_edges;
layout(rg32f, binding = 3) uniform writeonly image2D u_out_edge_factors;
const uint NO_FACE = 0xFFFFFFFFu;
#else
layout(binding = 17) uniform sampler2D u_edge_factors;
layout(binding = 10) uniform usampler2D u_corners;  // per triangle its vertices
layout(binding = 11) uniform usampler2D u_triangle_edges;  // its edges opposite corners 0-2
layout(std430, binding = 3) writeonly buffer Factors { vec4 factors[]; };
#endif
const uint EDGE_BEHIND = 1u;  // reaches behind the camera's image plane
const uint EDGE_FRONT = 2u;   // reaches in front of it
const uint EDGE_UNCONVERGED = 4u;  // an end's retarded time did not converge
// EDGE_OUTSIDE << i: an edge that shows nothing inside the view, all of it beyond edge i of
// the image (u_outside_caps[i]; objects at rest, and in uniform motion without spin)
const uint EDGE_OUTSIDE = 8u;
const uint EDGES_OUTSIDE = 15u * EDGE_OUTSIDE;
// The draw split: triangles with every factor 1 go to the plain path (their corner indices as
// elements, with a glDrawElementsIndirect command), the others to the tessellated path (a
// triangle list with a glDrawArraysIndirect command), split again: triangles whose
// sub-triangles may wrap around the camera (an edge reaches behind its image plane) get the
// fragment stage that discards misplaced fragments, the others one without discard, so that
// the depth test can run before shading. The CPU zeroes the counts first.
#ifndef EDGE_PASS
layout(std430, binding = 7) writeonly buffer PlainList { uint plain_list[]; };
layout(std430, binding = 8) writeonly buffer TessList { uint tess_list[]; };
// Two DrawElementsIndirect commands: [0] the plain triangles shaded per pixel (elements from
// the front of plain_elements), [1] those smaller than u_vertex_shading_px on screen, shaded
// at their corners (elements from the back; its firstIndex, 3 m at reset, is lowered here).
layout(std430, binding = 9) buffer PlainDraw { uint plain_draw[]; };
layout(std430, binding = 11) writeonly buffer PlainElements { uint plain_elements[]; };
layout(std430, binding = 12) writeonly buffer TessFactors { vec4 tess_factors[]; };  // by list slot
// tess_draw[4]: the estimated primitives of both tessellated lists (as _draw_patches
// estimates them), for the renderer's choice of deferred shading.
layout(std430, binding = 10) buffer TessDraw { uint tess_draw[]; };
layout(std430, binding = 13) writeonly buffer WrapList { uint wrap_list[]; };
layout(std430, binding = 14) writeonly buffer WrapFactors { vec4 wrap_factors[]; };
layout(std430, binding = 15) buffer WrapDraw { uint wrap_draw[]; };
#endif
// This object's part of the arrays all objects share (rasterizer/gpu_mesh.py,
// WorkArrays): its first edge, its first triangle, its draw commands' first uint.
uniform uint u_edge_base;
uniform uint u_triangle_base;
uniform uint u_command_base;

uniform uint u_count;          // number of triangles (edges in the edge pass)
#ifdef CONST_u_mode  // a specialised program (rasterizer/programs.py): folded away
const int u_mode = CONST_u_mode;
#else
uniform int u_mode;  // 0 off, 1 adaptive (eq 10), 2 outline (eq 11)
#endif
uniform float u_max_factor;    // hardware maximum or user cap
uniform float u_front_w;       // w above which a point is in front of the near plane
uniform float u_focal_px;      // pixels per radian at the image centre
uniform float u_edge_magnification;  // 1/cos^2 of the half-diagonal field of view
uniform float u_vertex_shading_px;  // tolerances.VERTEX_SHADING_BELOW_PX (0: never)
uniform vec4 u_behind_cap;     // (k, c): world directions d with k.d > c are seen behind the
                               // camera's image plane (projection.py: behind_camera_cap)
uniform vec4 u_outside_caps[4];  // (k, c) per edge of the image (right, left, top, bottom):
                               // directions in the object's rest frame seen beyond it,
                               // widened by tolerances.VIEW_CULL_MARGIN_PX (projection.py:
                               // outside_view_caps); (0, 0, 0, 1) culls nothing
uniform float u_view_cull_max_spread;  // tolerances.VIEW_CULL_MAX_SPREAD
uniform int u_cull_back;  // 1: a closed mesh wound counter-clockwise from outside, the camera
                          // outside it (frame_plan.py): its plain triangles seen from behind
                          // are hidden by the surface in front of them
uniform int u_cull_faces;  // 1: as u_cull_back, and the object rigid in one inertial frame
                           // (at rest, or uniform motion without spin): whole faces culled
uniform vec4 u_camera_object;  // the camera's place in that frame (object axes) and a margin

// Whether the plane of triangle t has the camera behind it in the object's rest frame: there
// the object stands still, light goes in straight lines, and every point of the face sends
// its light to the camera into the body (seen from behind, hidden; docs/conventions.md).
bool face_turned_away(uint t) {
    vec4 plane = FETCH(u_face_planes, u_mesh_triangle_base + t);
    return dot(plane.xyz, u_camera_object.xyz) - plane.w < -u_camera_object.w;
}

// S' is where the straight edge shows the midpoint: the rasterizer interpolates
// perspective-correctly, so that is the projection of the clip-space midpoint of the ends (the
// paper takes the screen midpoint, which also counts the foreshortening a straight edge draws
// exactly); projection.py (edge_tessellation_factor, s_drawn).
float edge_factor(vec2 s_minus, vec2 s_mid, vec2 s_plus, vec2 s_drawn) {
    vec2 dev = s_mid - s_drawn;  // S - S'
    float err = length(dev);     // eq 9
    if (u_mode == 2) {
        vec2 d = s_plus - s_minus;
        float len = length(d);
        if (len > 0.0) {
            err = abs(d.x * dev.y - d.y * dev.x) / len;  // |S - S''| (eq 11)
        }
    }
    return clamp(ceil(2.0 * sqrt(err)), 1.0, u_max_factor);  // eq 10 / 11
}

// Whether the great-circle arc between unit directions u and v reaches the cap {k.x > c}.
// CPU reference: terrell/physics/projection.py (arc_reaches_cap).
bool arc_reaches_cap(vec3 k, float c, vec3 u, vec3 v) {
    if (dot(k, u) > c || dot(k, v) > c) {
        return true;
    }
    vec3 m = cross(u, v);
    float mlen = length(m);
    if (mlen <= 1e-12) {
        return false;
    }
    m /= mlen;
    vec3 p = k - dot(k, m) * m;
    float plen = length(p);
    if (plen <= 1e-12) {
        return false;
    }
    p /= plen;
    return dot(cross(u, p), m) >= 0.0 && dot(cross(p, v), m) >= 0.0 && dot(k, p) > c;
}

// Whether a flat triangle's interior (seen from the camera) contains the cap's axis k.
bool contains_direction(vec3 k, vec3 a, vec3 b, vec3 d) {
    float s0 = dot(k, cross(a, b));
    float s1 = dot(k, cross(b, d));
    float s2 = dot(k, cross(d, a));
    bool same = (s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0);
    return same && dot(k, a + b + d) > 0.0;
}

// An edge that crosses the camera's image plane has no usable pixel positions. Its error is
// measured on the direction sphere: the angle from the midpoint's apparent direction to the
// great circle through its ends' directions, in pixels at the image centre (u_focal_px per
// radian) times the largest magnification of the perspective inside the view
// (u_edge_magnification = 1/cos² of the half-diagonal field of view); then eq 10.
// CPU reference: terrell/physics/projection.py (crossing_edge_factor).
float crossing_edge_factor(vec3 Qa, vec3 Qm, vec3 Qb) {
    vec3 n = cross(normalize(Qa), normalize(Qb));
    float nlen = length(n);
    if (nlen <= 1e-9) {
        return u_max_factor;
    }
    float err = asin(min(abs(dot(normalize(Qm), n / nlen)), 1.0));
    // x4: the midpoint alone underestimates an arc that swings through the image plane
    return clamp(ceil(4.0 * sqrt(err * u_focal_px * u_edge_magnification)), 1.0, u_max_factor);
}

// View culling. In the rest frame of an object at rest or in uniform motion without spin,
// the directions (towards the source) that a straight edge shows from the camera's event are
// the great-circle arc between its ends' directions. Only those objects are culled.
bool view_culled_kind() {
    return u_motion_kind == 0 || (u_motion_kind == 1 && u_spin_kind == 0);
}

// The direction of the emission point (emission offset rel, a past null separation) in the
// object's rest frame: the world frame at rest, else the boost by the object's velocity.
vec3 rest_frame_direction(vec3 rel) {
    float b = length(u_object_velocity);
    if (u_motion_kind == 0 || b == 0.0) {
        return normalize(rel);
    }
    float ig = u_object_inv_gamma;
    return normalize(boost_null_by(rel, u_object_velocity / b, b, 1.0 / ig, ig * ig).xyz);
}

// Bit i is set when no point of the arc lies outside cap i, i.e. the arc does not reach the
// cap {-k.d > -c} about -k. The quick tests bound the arc by its chord spread from dir_a (as
// in edge_result). CPU reference: terrell/physics/projection.py (outside_view).
uint outside_bits(vec3 dir_a, vec3 dir_b) {
    float spread = distance(dir_a, dir_b);
    uint bits = 0u;
    for (int i = 0; i < 4; ++i) {
        vec3 k = u_outside_caps[i].xyz;
        float c = u_outside_caps[i].w;
        float kd = dot(k, dir_a);
        bool outside = kd - spread > c
                       || (kd + spread > c && !arc_reaches_cap(-k, -c, dir_a, dir_b));
        bits |= outside ? (EDGE_OUTSIDE << uint(i)) : 0u;
    }
    return bits;
}

#ifdef EDGE_PASS
// The emission point of an edge midpoint, its retarded time started from its ends' mean.
vec3 midpoint_offset(vec3 P, float delay_a, float delay_b) {
    if (u_motion_kind == 0) {
        return relative_position(P);
    }
    int iterations;
    bool converged;
    vec3 r;
    retarded_delay(P, 0.5 * (delay_a + delay_b), iterations, converged, r);
    return r;
}

// The factor of the edge between vertices a and b and its EDGE_* flags.
vec2 edge_result(uint a, uint b) {
    Projected pa = projected_at(a);
    Projected pb = projected_at(b);
    if (pa.extra.w == 0.0 || pb.extra.w == 0.0) {
        return vec2(0.0, float(EDGE_UNCONVERGED));
    }
    vec4 ca = pa.clip;
    vec4 cb = pb.clip;
    bool a_front = ca.w > u_front_w;
    bool b_front = cb.w > u_front_w;
    vec3 dir_a = normalize(pa.rel.xyz);
    vec3 dir_b = normalize(pb.rel.xyz);
    vec3 k = u_behind_cap.xyz;
    float cap = u_behind_cap.w;
    // Every direction of the arc lies within |dir_b - dir_a| of dir_a, so k.x <= k.dir_a +
    // that distance: when this bound stays below a cap's boundary, the arc misses that cap
    // and its test can be skipped (exactly).
    float spread = distance(dir_a, dir_b);
    bool may_reach_behind = dot(k, dir_a) + spread > cap;
    bool may_reach_front = -dot(k, dir_a) + spread > -cap;
    vec3 P_mid = 0.5 * (FETCH(u_positions, u_mesh_vertex_base + a).xyz
                        + FETCH(u_positions, u_mesh_vertex_base + b).xyz);
    vec3 rel_mid = midpoint_offset(P_mid, pa.extra.y, pb.extra.y);
    vec3 Qm = camera_frame(rel_mid).xyz;
    vec4 m = clip_from_camera_frame(Qm);
    bool m_front = m.w > u_front_w;
    bool edge_behind = !(a_front && b_front && m_front)
                       || (may_reach_behind && arc_reaches_cap(k, cap, dir_a, dir_b));
    bool edge_front = a_front || b_front || m_front
                      || (may_reach_front && arc_reaches_cap(-k, -cap, dir_a, dir_b));
    float f;
    if (edge_behind) {
        vec3 Qa = camera_frame(pa.rel.xyz).xyz;
        vec3 Qb = camera_frame(pb.rel.xyz).xyz;
        f = edge_front ? crossing_edge_factor(Qa, Qm, Qb) : 1.0;
    } else {
        f = edge_factor(pixel_from_clip(ca), pixel_from_clip(m), pixel_from_clip(cb),
                        pixel_from_clip(0.5 * (ca + cb)));
    }
    uint flags = (edge_behind ? EDGE_BEHIND : 0u) | (edge_front ? EDGE_FRONT : 0u);
    if (view_culled_kind()) {
        flags |= outside_bits(rest_frame_direction(pa.rel.xyz), rest_frame_direction(pb.rel.xyz));
    }
    return vec2(f, float(flags));
}

void main() {
    uint i = OBJECT_INVOCATION;  // this object's edge (object_records.py)
    if (i < u_count) {
        uvec4 edge = FETCH(u_edges, u_mesh_edge_base + i);  // (a, b, face 0, face 1)
        if (u_cull_faces != 0 && edge.z != NO_FACE && face_turned_away(edge.z)
            && face_turned_away(edge.w)) {
            STORE(u_out_edge_factors, u_edge_base + i, vec4(1.0, 0.0, 0.0, 0.0));  // no triangle on it is
            return;                                                   // drawn: no solve
        }
        STORE(u_out_edge_factors, u_edge_base + i, vec4(edge_result(edge.x, edge.y), 0.0, 0.0));
    }
}
#else
// The factors of a triangle with edges ``edges`` (opposite corners 0, 1, 2) and corner
// emission offsets ``rel``: (outer for the edges opposite corners 0, 1, 2; inner);
// all 0 when it is not drawn. ``wraps``: an edge reaches behind the camera's image plane, so
// sub-triangles may wrap around the camera.
vec4 triangle_factors(uvec3 edges, vec3 rel[3], out bool wraps) {
    wraps = false;
    if (u_mode == 0) {
        return vec4(1.0);
    }
    vec4 f = vec4(0.0);
    bool reaches_front = false;
    bool curved_crossing = false;
    uint outside = EDGES_OUTSIDE;  // the image edges that all three edges lie beyond
    for (int e = 0; e < 3; ++e) {
        // outer[e] is the edge between corners e+1 and e+2 (GL convention).
        vec2 edge = FETCH(u_edge_factors, u_edge_base + edges[e]).xy;
        uint flags = uint(edge.y);
        if ((flags & EDGE_UNCONVERGED) != 0u) {
            return vec4(0.0);  // a corner's retarded time did not converge: not drawn
        }
        bool edge_behind = (flags & EDGE_BEHIND) != 0u;
        f[e] = edge.x;
        outside &= flags;
        reaches_front = reaches_front || (flags & EDGE_FRONT) != 0u;
        wraps = wraps || edge_behind;
        curved_crossing = curved_crossing || (edge_behind && edge.x > 1.0);
    }
    vec3 dir[3];
    for (int i = 0; i < 3; ++i) {
        dir[i] = normalize(rel[i]);
    }
    vec3 k = u_behind_cap.xyz;
    float cap = u_behind_cap.w;
    // Every direction of the (spherical) triangle lies within the larger corner distance of
    // corner 0 (as above): the interior tests below are skipped when it cannot reach a cap.
    float spread = max(distance(dir[0], dir[1]), distance(dir[0], dir[2]));
    // View culling: all three edges beyond one edge of the image, and the triangle (not wider
    // than tolerances.VIEW_CULL_MAX_SPREAD) not around the view there: shows nothing in it.
    if (outside != 0u) {
        vec3 rd[3];
        for (int i = 0; i < 3; ++i) {
            rd[i] = u_motion_kind == 0 ? dir[i] : rest_frame_direction(rel[i]);
        }
        if (max(distance(rd[0], rd[1]), distance(rd[0], rd[2])) < u_view_cull_max_spread) {
            for (int i = 0; i < 4; ++i) {
                if ((outside & (EDGE_OUTSIDE << uint(i))) != 0u
                    && !contains_direction(-u_outside_caps[i].xyz, rd[0], rd[1], rd[2])) {
                    return vec4(0.0);
                }
            }
        }
    }
    bool may_reach_behind = dot(k, dir[0]) + spread > cap;
    bool may_reach_front = -dot(k, dir[0]) + spread > -cap;
    bool surrounds_behind = may_reach_behind && contains_direction(k, dir[0], dir[1], dir[2]);
    wraps = wraps || surrounds_behind;
    reaches_front = reaches_front
                    || (may_reach_front && contains_direction(-k, dir[0], dir[1], dir[2]));
    // A triangle around the direction straight behind the view wraps around the camera:
    // its interior needs all the subdivision there is, whatever its edges need.
    // One with a curved edge across the image plane, or with an edge at the factor cap (where
    // eq 10's error model saturates and an interior coarser than that edge would cross the
    // true outline next to it), gets the largest of its edge factors; otherwise the paper's
    // mean of the three.
    float largest = max(f.x, max(f.y, f.z));
    bool capped = largest >= u_max_factor;
    f.w = (surrounds_behind && reaches_front)
        ? u_max_factor
        : ((curved_crossing || capped) ? largest : (f.x + f.y + f.z) / 3.0);
    return reaches_front ? f : vec4(0.0);  // wholly behind the camera: culled
}

// The pixel positions of a triangle's corners (clip coordinates ``clip``); false when one is
// not in front of the camera.
bool corner_pixels(vec4 clip[3], out vec2 px[3]) {
    for (int i = 0; i < 3; ++i) {
        if (clip[i].w <= u_front_w) {
            return false;
        }
        px[i] = pixel_from_clip(clip[i]);
    }
    return true;
}

// Whether a triangle with corner pixels ``px`` (all in front of the camera) has every edge
// shorter than u_vertex_shading_px on screen.
bool smaller_than_shading_limit(vec2 px[3]) {
    float longest = max(distance(px[0], px[1]),
                        max(distance(px[1], px[2]), distance(px[2], px[0])));
    return longest < u_vertex_shading_px;
}

// Whether a plain triangle with corner pixels ``px`` (all in front of the camera) is seen from
// behind: its image wound clockwise (pixels, y down: counter-clockwise on the screen is
// front-facing). A light ray leaves a surface point towards the camera from its outer side
// exactly where the apparent image keeps the surface's orientation, so on a closed opaque
// surface a triangle seen from behind is hidden (the projection only fixes where; eq 3-7).
bool seen_from_behind(vec2 px[3]) {
    vec2 a = px[1] - px[0];
    vec2 b = px[2] - px[0];
    return a.x * b.y - a.y * b.x > 0.0;
}

uniform int u_sample_count;  // the coverage test (rasterizer/sample_pattern.py); 0: off
uniform vec2 u_sample_positions[8];  // in a pixel, from its lower left corner (x right, y up)
uniform float u_coverage_margin;     // px: a sample nearer than this to a triangle is covered

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Whether a plain triangle with corner pixels ``px`` (all in front of the camera; y down)
// covers no sample point of any pixel, none nearer to it than u_coverage_margin: the
// rasterizer makes no fragment of it (rasterizer/sample_pattern.py). Only triangles within
// 2 px both ways are tested (at most 3 x 3 places of each sample); larger ones are drawn.
bool covers_no_sample(vec2 px[3]) {
    vec2 w[3];  // GL window coordinates (y up), where the sample positions are given
    for (int i = 0; i < 3; ++i) {
        w[i] = vec2(px[i].x, u_viewport.y - px[i].y);
    }
    vec2 lo = min(min(w[0], w[1]), w[2]) - u_coverage_margin;
    vec2 hi = max(max(w[0], w[1]), w[2]) + u_coverage_margin;
    vec2 e[3] = vec2[3](w[1] - w[0], w[2] - w[1], w[0] - w[2]);
    float area = cross2(e[0], w[2] - w[0]);
    if (!(hi.x - lo.x <= 2.0 && hi.y - lo.y <= 2.0 && area != 0.0)) {
        return false;  // large, degenerate, or not finite: drawn
    }
    // inward unit normals scaled by the winding: dist[i] > 0 inside edge i
    vec3 inv_len = sign(area) / vec3(length(e[0]), length(e[1]), length(e[2]));
    for (int k = 0; k < u_sample_count; ++k) {
        vec2 s = u_sample_positions[k];
        vec2 first = ceil(lo - s);
        vec2 last = floor(hi - s);
        for (float x = first.x; x <= last.x; x += 1.0) {
            for (float y = first.y; y <= last.y; y += 1.0) {
                vec2 p = vec2(x, y) + s;
                vec3 dist = vec3(cross2(e[0], p - w[0]), cross2(e[1], p - w[1]),
                                 cross2(e[2], p - w[2])) * inv_len;
                if (all(greaterThanEqual(dist, vec3(-u_coverage_margin)))) {
                    return false;
                }
            }
        }
    }
    return true;
}

// The draw split, aggregated per work group: one global atomic per group and list.
shared uint s_count[4];
shared uint s_base[4];
shared uint s_primitives;

void main() {
    uint t = OBJECT_INVOCATION;  // this object's triangle (object_records.py)
    if (gl_LocalInvocationIndex < 4u) {
        s_count[gl_LocalInvocationIndex] = 0u;
    }
    if (gl_LocalInvocationIndex == 0u) {
        s_primitives = 0u;
    }
    barrier();
    // 0 plain, 1 tessellated, 2 tessellated and may wrap, 3 plain and shaded at the corners,
    // -1 not drawn
    int list = -1;
    uint slot = 0u;
    vec4 f = vec4(0.0);
    uvec3 corners = uvec3(0u);
    if (t < u_count) {
        bool wraps = false;
        vec3 rel[3];
        vec4 clip[3];
        corners = FETCH(u_corners, u_mesh_triangle_base + t).xyz;
        if (u_cull_faces != 0 && face_turned_away(t)) {
            f = vec4(0.0);
        } else {
            for (int i = 0; i < 3; ++i) {  // the corners, read once
                rel[i] = FETCH(u_projected_rel, u_vertex_base + corners[i]).xyz;
                clip[i] = FETCH(u_projected_clip, u_vertex_base + corners[i]);
            }
            f = triangle_factors(FETCH(u_triangle_edges, u_mesh_triangle_base + t).xyz, rel, wraps);
        }
        factors[u_triangle_base + t] = f;
        if (f.x != 0.0 || f.y != 0.0 || f.z != 0.0) {
            bool plain = f.x == 1.0 && f.y == 1.0 && f.z == 1.0 && f.w <= 1.0;
            list = plain ? 0 : (wraps ? 2 : 1);
            vec2 px[3];
            if (list == 0 && corner_pixels(clip, px)) {
                if (u_cull_back != 0 && seen_from_behind(px)) {
                    list = -1;
                } else if (u_sample_count > 0 && covers_no_sample(px)) {
                    list = -1;  // no fragment: nothing to draw
                } else if (u_vertex_shading_px > 0.0 && smaller_than_shading_limit(px)) {
                    list = 3;
                }
            }
        }
        if (list >= 0) {
            slot = atomicAdd(s_count[list], 1u);
            if (list == 1 || list == 2) {
                float inner = ceil(f.w);
                atomicAdd(s_primitives, uint(1.5 * inner * inner + f.x + f.y + f.z + 1.0));
            }
        }
    }
    barrier();
    if (gl_LocalInvocationIndex == 0u) {
        uint c = u_command_base;
        s_base[0] = atomicAdd(plain_draw[c], 3u * s_count[0]) / 3u;
        s_base[1] = atomicAdd(tess_draw[c], 3u * s_count[1]) / 3u;
        s_base[2] = atomicAdd(wrap_draw[c], 3u * s_count[2]) / 3u;
        s_base[3] = atomicAdd(plain_draw[c + 5u], 3u * s_count[3]) / 3u;
        // the running totals only grow: the least 3 (m - total) is 3 (m - final total); the
        // first index counts from the start of the shared element buffer
        atomicMin(plain_draw[c + 7u], 3u * (u_triangle_base + u_count - (s_base[3] + s_count[3])));
        atomicAdd(tess_draw[c + 4u], s_primitives);
    }
    barrier();
    if (list == 0 || list == 3) {
        uint k = u_triangle_base + (list == 0 ? s_base[0] + slot : u_count - 1u - (s_base[3] + slot));
        plain_list[k] = t;
        plain_elements[3u * k] = corners.x;
        plain_elements[3u * k + 1u] = corners.y;
        plain_elements[3u * k + 2u] = corners.z;
    } else if (list == 1) {
        tess_list[u_triangle_base + s_base[1] + slot] = t;
        tess_factors[u_triangle_base + s_base[1] + slot] = f;  // read back on llvmpipe to batch the draws
    } else if (list == 2) {
        wrap_list[u_triangle_base + s_base[2] + slot] = t;
        wrap_factors[u_triangle_base + s_base[2] + slot] = f;
    }
}
#endif
