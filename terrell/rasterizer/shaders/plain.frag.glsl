#version 450
// The non-relativistic baseline: ordinary RGB Phong with the rest-frame colours.
#define MAX_LIGHTS 8

in vec3 v_to_camera;
in vec3 v_normal;
out vec4 frag_color;

#ifdef CONST_u_n_lights  // compiled per number of lights (as the relativistic programs are)
const int u_n_lights = CONST_u_n_lights;
#else
uniform int u_n_lights;
#endif
uniform vec3 u_light_to[MAX_LIGHTS];
uniform vec3 u_reflected_rgb[MAX_LIGHTS];  // intensity * rho B(T_light) at rest, linear sRGB
uniform vec3 u_light_rgb[MAX_LIGHTS];      // intensity * B(T_light) at rest, linear sRGB
uniform vec3 u_emission_rgb;               // E * B(T_surface) at rest, linear sRGB
uniform vec4 u_phong;                      // (ambient, diffuse, specular, shininess)

void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(v_to_camera);
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    vec3 rgb = u_emission_rgb;
    for (int l = 0; l < u_n_lights; ++l) {
        vec3 L = u_light_to[l];
        float ndl = dot(n, L);
        float specular = 0.0;
        if (ndl > 0.0) {
            float rdv = max(dot(reflect(-L, n), v), 0.0);
            specular = u_phong.z * (u_phong.w > 0.0 ? pow(rdv, u_phong.w) : 1.0);
        }
        rgb += (u_phong.x + u_phong.y * max(ndl, 0.0)) * u_reflected_rgb[l]
               + specular * u_light_rgb[l];
    }
    frag_color = vec4(rgb, 1.0);
}
