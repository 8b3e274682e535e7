#version 450
// Fragment stage: relativistic Phong (per pixel) or Gouraud (interpolated from the
// evaluation stage), then XYZ -> linear sRGB into a float framebuffer.
#include "texel_arrays.glsl"
#include "relativity.glsl"
#include "object.glsl"
#include "motion.glsl"
#include "spectral.glsl"
#include "albedo.glsl"
#include "shading.glsl"

in vec3 v_q;
in vec3 v_seen;      // camera-frame apparent position, perspective-correct: it points exactly
                     // through this fragment's pixel centre
in vec3 v_normal;
in float v_delay;
// Gouraud: received XYZ interpolated from the vertices, at a covered sample (centroid): at
// the pixel centre a triangle smaller than the pixel would extrapolate it, even below zero
centroid in vec3 v_xyz;
in float v_valid;    // 0 where a tessellated vertex's retarded time did not converge
flat in int v_triangle;
#ifdef ALBEDO_BASIS
in vec3 v_albedo;
in vec3 v_uv;
#endif
layout(location = 0) out vec4 frag_color;
#if defined(CONST_u_deferred) && CONST_u_deferred == 1 && CONST_u_motion_kind == 2
// An accelerated object's deferred record goes on in a second attachment: the velocity of the
// object's comoving frame at the point's emission (beta, 1/gamma), which differs per point
// (targets.py: RenderTarget.motion_fbo; deferred.frag.glsl reads it per sample).
#define DEFERRED_MOTION_OUTPUT
layout(location = 1) out vec4 frag_motion;
#endif
const float SHADED = -1.0;  // alpha of a shaded colour; records carry their slot (>= 0)

layout(std430, binding = 7) readonly buffer PlainList { uint plain_list[]; };
layout(std430, binding = 9) readonly buffer PlainDraw { uint plain_draw[10]; };  // this object's
uniform uint u_triangle_base;  // its first triangle in the shared element buffer (gpu_mesh.py)

#ifdef CONST_u_wireframe  // a specialised program (rasterizer/programs.py): folded away
const int u_wireframe = CONST_u_wireframe;
#else
uniform int u_wireframe;
#endif
uniform vec3 u_wireframe_color;
#ifdef CONST_u_output_ids  // a specialised program (rasterizer/programs.py): folded away
const int u_output_ids = CONST_u_output_ids;
#else
uniform int u_output_ids;  // 1: write (object index, triangle index) instead of colour
#endif
uniform int u_object_index;
#ifdef CONST_u_plain_path  // a specialised program (rasterizer/programs.py): folded away
const int u_plain_path = CONST_u_plain_path;
#else
uniform int u_plain_path;  // 1: drawn by the plain (untessellated) path
#endif
#ifdef CONST_u_direct
const int u_direct = CONST_u_direct;
#else
uniform int u_direct;        // 1: the mesh drawn directly (triangle = gl_PrimitiveID)
#endif
#ifdef CONST_u_corner_list
const int u_corner_list = CONST_u_corner_list;
#else
uniform int u_corner_list;   // 1: the plain triangles shaded at their corners (command [1])
#endif
#ifdef CONST_u_wrap_check
const int u_wrap_check = CONST_u_wrap_check;
#else
uniform int u_wrap_check;    // 1: the patches may wrap around the camera (see below)
#endif
#ifdef CONST_u_deferred
const int u_deferred = CONST_u_deferred;
#else
uniform int u_deferred;  // 1: write the pixel's deferred record (deferred.frag.glsl)
#endif
uniform int u_deferred_slot;  // this object's material record in the deferred pass
uniform float u_max_fragment_error;  // px: fragments drawn farther from their true place are
                                     // flat sub-triangles that wrap around the camera

void main() {
    // Only moving objects have vertices whose retarded time may not converge, and only
    // tessellated triangles with an edge behind the camera's image plane can wrap around the
    // camera (compute shader (2) lists them apart): every other draw has no discard, so the
    // depth test can run before this stage.
    if (u_motion_kind != 0 && v_valid < 0.999) {
        discard;
    }
    if (u_wrap_check != 0) {
        vec4 true_clip = clip_from_camera_frame(camera_frame(v_q).xyz);
        if (true_clip.w <= 0.0) {
            discard;  // the interpolated point is really behind the camera
        }
        vec2 true_px = pixel_from_clip(true_clip);
        vec2 frag_px = vec2(gl_FragCoord.x, u_viewport.y - gl_FragCoord.y);
        if (distance(true_px, frag_px) > u_max_fragment_error) {
            discard;
        }
    }
    if (u_output_ids != 0) {
        // the corner-shaded list's elements start at its command's firstIndex
        uint first = u_corner_list != 0 ? plain_draw[7] / 3u - u_triangle_base : 0u;
        int triangle = u_plain_path != 0 ? int(plain_list[first + uint(gl_PrimitiveID)])
                                         : v_triangle;
        if (u_direct != 0) {
            triangle = gl_PrimitiveID;
        }
        frag_color = vec4(float(u_object_index), float(triangle), 0.0, 1.0);
        return;
    }
    // Colour outputs carry alpha SHADED (deferred.frag.glsl: "this sample is shaded")
    if (u_wireframe != 0) {
        frag_color = vec4(u_wireframe_color, SHADED);
        return;
    }
    if (u_deferred != 0) {
        // The shading depends on the pixel's direction, the point's normal at emission
        // (world axes, comoving frame), the material and the velocity of the comoving frame
        // at emission only, so the deferred pass shades it once per pixel record instead of
        // once per covered pixel block per triangle. Here, as surface_xyz_seen does: the spin
        // at the point's delay is applied to the normal, and an accelerated object's velocity
        // there goes into the second attachment (uniform motion: the material's).
        vec3 normal = v_normal;
        if (u_motion_kind != 0) {
            MotionState m = motion_at(v_delay);
            normal = spin_at(v_delay, m) * v_normal;
#ifdef DEFERRED_MOTION_OUTPUT
            frag_motion = vec4(m.beta, m.inv_gamma);
#endif
        }
        frag_color = vec4(normal, float(u_deferred_slot));
        return;
    }
    // Per pixel, an object at rest is seen with the eta of the light arriving at the pixel
    // centre: exact there, where eq 5 at the interpolated point v_q would be off by the
    // tessellation error, which the steep Wien tail of a red-shifted spectrum magnifies (tens
    // of percent in dim pixels; tests/test_render.py). A moving object's shading divides eta
    // by its own Doppler factor towards the same point, so both come from v_q and their
    // ratio stays exact (e.g. 1 for a co-moving camera).
    float eta_camera = u_motion_kind == 0 ? doppler_factor_seen(normalize(v_seen))
                                          : camera_frame(v_q).w;
#ifdef ALBEDO_BASIS
    g_albedo = albedo_at(v_albedo, v_uv);  // per pixel (these objects are never Gouraud)
#endif
    vec3 xyz = u_gouraud != 0 ? v_xyz : surface_xyz_seen(v_q, v_normal, v_delay, eta_camera);
#ifdef REST_FRAME_COLOURS
    vec3 rgb = xyz;  // the rest-frame colours are given in linear sRGB (shading.glsl)
#else
    vec3 rgb = u_xyz_to_rgb * xyz;
#endif
    if (any(isnan(rgb)) || any(isinf(rgb))) {
        rgb = vec3(0.0);  // never reached for finite input; NaN must not reach a pixel
    }
    frag_color = vec4(rgb, SHADED);
}
