// Per-pixel RGB albedo of an object with vertex colours or a texture (docs/appearance.md).
// Compiled in by the define ALBEDO_BASIS (and ALBEDO_TEXTURE for a texture): the albedo
// (r, g, b) = factor x vertex colour x texel is spectrally upsampled by the Mallett-Yuksel
// basis, rho = r B_r + g B_g + b B_b, so every shaded term is the same linear combination of
// the three basis spectra's terms: shading.glsl reads three Doppler rows (or 2-D layers) per
// light and sums them with g_albedo. Filtering a texture (mip-maps, linear in the sRGB-decoded
// texels) therefore filters the shifted colour exactly. CPU twin:
// terrell/physics/reflectance.py (rgb_reflectance), terrell/rasterizer/albedo.py.
#ifdef ALBEDO_BASIS
struct AlbedoVertex {
    vec4 color;  // linear vertex colour (white where the mesh has none), 1
    vec4 uv;     // (u, v, layer, 0): v counted down the image from its top row; layer 0: no
                 // texel, k: layer k - 1 of the texture array (one per part of the mesh)
};
layout(std430, binding = 26) readonly buffer AlbedoVertices { AlbedoVertex albedo_vertices[]; };
uniform vec3 u_albedo_factor;             // the material's color (white if none)
uniform int u_row_basis[24];              // 1-D LUT row of basis k under light l at [3 l + k]
uniform int u_layer_basis[24];            // 2-D LUT layer of the same (moving objects)
uniform ivec3 u_row_emission_basis;       // 1-D LUT rows of the basis' emission
uniform vec3 u_rest_basis_rgb[24];        // REST_FRAME_COLOURS: linear sRGB at rest
uniform vec3 u_rest_emission_basis_rgb[3];
#ifdef ALBEDO_TEXTURE
uniform sampler2DArray u_albedo_texture;  // linear RGBA (decoded from sRGB), mip-mapped
#endif
vec3 g_albedo = vec3(1.0);  // the albedo of the point being shaded (set before shading)

// The albedo of a fragment from the interpolated vertex colour and texture coordinates.
vec3 albedo_at(vec3 vertex_color, vec3 uv) {
    vec3 texel = vec3(1.0);
#ifdef ALBEDO_TEXTURE
    // sampled unconditionally: implicit derivatives need uniform control flow. The layer is
    // constant over a triangle (a part's vertices share it); the array read rounds the
    // interpolated value to the nearest layer.
    vec3 texel_rgb = texture(u_albedo_texture, vec3(uv.xy, uv.z - 1.0)).rgb;
    texel = mix(vec3(1.0), texel_rgb, clamp(uv.z, 0.0, 1.0));
#endif
    return u_albedo_factor * vertex_color * texel;
}
#endif
