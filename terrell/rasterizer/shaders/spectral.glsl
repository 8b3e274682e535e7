// Exact Doppler colour through a look-up table (PAPER.md §2-3; docs/colour.md).
// Row r of u_lut holds ln XYZ of one rest-frame spectrum's received radiance
// eta^5 L(lambda' eta) integrated against the CIE 1931 CMFs, sampled uniformly in ln eta.
// CPU reference: terrell/physics/spectra.py (doppler_lut, lookup_doppler_lut).
// Row r's sample i at doppler_lut[r * u_lut_samples + i] (render/lut.py: a storage buffer,
// which llvmpipe reads faster than a texture; the shader interpolates itself either way).
layout(std430, binding = 20) readonly buffer DopplerLUT { vec4 doppler_lut[]; };
uniform vec2 u_lut_range;  // (ln eta_min, ln eta_max)
uniform int u_lut_samples;

uniform mat3 u_xyz_to_rgb;  // XYZ -> linear sRGB (terrell.physics.spectra.XYZ_TO_LINEAR_SRGB)

vec3 doppler_xyz(int row, float log_eta) {
    float u = (log_eta - u_lut_range.x) / (u_lut_range.y - u_lut_range.x)
              * float(u_lut_samples - 1);
    int i = clamp(int(floor(u)), 0, u_lut_samples - 2);
    float s = u - float(i);  // outside [0, 1] beyond the table: linear extrapolation
    int k = row * u_lut_samples + i;
    vec3 a = doppler_lut[k].xyz;
    vec3 b = doppler_lut[k + 1].xyz;
    return exp(min(mix(a, b, s), vec3(80.0)));
}
