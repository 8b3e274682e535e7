// Exact Doppler colour through a look-up table (PAPER.md §2-3; docs/colour.md).
// Row r of u_lut holds ln XYZ of one rest-frame spectrum's received radiance
// eta^5 L(lambda' eta) integrated against the CIE 1931 CMFs, sampled uniformly in ln eta.
// CPU reference: terrell/physics/spectra.py (doppler_lut, lookup_doppler_lut).
// Row r's sample i at element r * u_lut_samples + i of u_doppler_lut (rasterizer/lut.py: a
// texel array, texel_arrays.glsl; the shader interpolates itself).
layout(binding = 19) uniform sampler2D u_doppler_lut;
uniform vec2 u_lut_range;  // (ln eta_min, ln eta_max)
uniform int u_lut_samples;

uniform mat3 u_xyz_to_rgb;  // XYZ -> linear sRGB (terrell.physics.spectra.XYZ_TO_LINEAR_SRGB)

// ln XYZ of row r at ln eta, interpolated (linear extrapolation beyond the table).
vec3 doppler_ln_xyz(int row, float log_eta) {
    float u = (log_eta - u_lut_range.x) / (u_lut_range.y - u_lut_range.x)
              * float(u_lut_samples - 1);
    int i = clamp(int(floor(u)), 0, u_lut_samples - 2);
    float s = u - float(i);  // outside [0, 1] beyond the table: linear extrapolation
    int k = row * u_lut_samples + i;
    vec3 a = FETCH(u_doppler_lut, k).xyz;
    vec3 b = FETCH(u_doppler_lut, k + 1).xyz;
    return mix(a, b, s);
}

// Effect switches ([effects] in the scene file, docs/appearance.md): compiled in by the
// defines EFFECT_NO_DOPPLER and EFFECT_NO_SEARCHLIGHT (EFFECT_SWITCHED: either), so the exact
// default costs nothing. CPU twin: terrell/physics/effects.py (colour_effect_ln_xyz).
#if defined(EFFECT_NO_DOPPLER) || defined(EFFECT_NO_SEARCHLIGHT)
#define EFFECT_SWITCHED
#endif

// ln XYZ of a term shown with the switched effects, from its exact value ln_shifted (the
// table read at the pixel's Doppler factors), its rest-frame value ln_rest (the table at
// eta = 1) and ln of the bolometric brightness gain of the exact shift (4 ln eta for a source
// seen with eta; 4 ln eta + 2 ln eta_L for a reflection of a light reaching a moving object
// with eta_L): without Doppler the rest colour times that gain (and without searchlight not
// even the gain); without searchlight the shifted colour at the rest luminance Y.
vec3 effect_ln_xyz(vec3 ln_shifted, vec3 ln_rest, float ln_gain) {
#if defined(EFFECT_NO_DOPPLER) && defined(EFFECT_NO_SEARCHLIGHT)
    return ln_rest;
#elif defined(EFFECT_NO_DOPPLER)
    return ln_rest + ln_gain;
#elif defined(EFFECT_NO_SEARCHLIGHT)
    return ln_shifted + (ln_rest.y - ln_shifted.y);
#else
    return ln_shifted;
#endif
}

vec3 doppler_xyz(int row, float log_eta) {
#ifdef EFFECT_SWITCHED
    vec3 ln_xyz = effect_ln_xyz(doppler_ln_xyz(row, log_eta), doppler_ln_xyz(row, 0.0),
                                4.0 * log_eta);
#else
    vec3 ln_xyz = doppler_ln_xyz(row, log_eta);
#endif
    return exp(min(ln_xyz, vec3(80.0)));
}
