// Relativistic projection shared by every stage (PAPER.md §3, eq 3-8).
// CPU reference: terrell/physics/light.py (camera_frame_directions) and
// terrell/physics/projection.py (project_points, clip_to_pixels).

uniform vec3 u_beta_dir;     // n = beta / |beta| (camera velocity direction, world frame)
#ifdef CONST_u_beta  // a specialised program for a camera at rest: folded away
const float u_beta = CONST_u_beta;
#else
uniform float u_beta;        // |beta|
#endif
uniform float u_gamma;       // gamma
uniform float u_inv_gamma2;  // 1 - |beta|^2, formed in float64 on the CPU as (1-b)(1+b)
uniform mat3 u_view;         // camera frame -> view coordinates: rows right, up, back (M_view)
uniform vec3 u_proj;         // (f / aspect, f, near): infinite far plane, reversed depth (M_proj)
uniform vec2 u_viewport;     // image size in pixels

// Eq 4-5: spatial part Q of L(beta)(-|q|, q) for the boost with speed b along unit n
// (gamma and 1 - b^2 given), and the Doppler factor eta = |Q| / |q|. The components along
// the motion are rewritten as quotients where their sums would cancel.
vec4 boost_null_by(vec3 q, vec3 n, float b, float gamma, float inv_gamma2) {
    float r = length(q);
    if (b == 0.0) {
        return vec4(q, 1.0);
    }
    float q_par = dot(q, n);
    vec3 q_perp = q - q_par * n;
    float perp2 = dot(q_perp, q_perp);
    float Q_par;
    float Q_len;
    if (q_par >= 0.0) {
        Q_par = gamma * (q_par + b * r);
        Q_len = gamma * (r + b * q_par);
    } else {
        Q_par = gamma * (b * b * perp2 - q_par * q_par * inv_gamma2) / (b * r - q_par);
        Q_len = gamma * (perp2 + q_par * q_par * inv_gamma2) / (r - b * q_par);
    }
    float eta = r > 0.0 ? Q_len / r : 1.0;
    return vec4(q_perp + Q_par * n, eta);
}

// The same with the camera's gamma (speed b along n: the camera's, or its reverse).
vec4 boost_null(vec3 q, vec3 n, float b) {
    return boost_null_by(q, n, b, u_gamma, u_inv_gamma2);
}

// The camera's boost (eq 4-5): the apparent position Q of the point q and its eta.
vec4 camera_frame(vec3 q) {
    return boost_null(q, u_beta_dir, u_beta);
}

// The world-frame direction (unit, towards the source) of light seen from unit camera-frame
// direction D: the inverse boost, L(-beta) (-|D|, D) is along (-|q|, q).
// CPU reference: terrell/physics/light.py (world_direction_seen).
vec3 world_direction_seen(vec3 D) {
    return normalize(boost_null(D, -u_beta_dir, u_beta).xyz);
}

// Eq 5's Doppler factor of light arriving from unit camera-frame direction D (towards the
// source; the fragment stage passes its pixel centre's), from a source at rest in the world
// frame: eta = |Q|/|q| = 1 / (gamma (1 - beta n.D)), and
// 1 - beta n.D = (1 - beta^2)/(1 + beta) + beta |D - n|^2 / 2 without cancellation.
// CPU reference: terrell/physics/light.py (doppler_factor_seen).
float doppler_factor_seen(vec3 D) {
    if (u_beta == 0.0) {
        return 1.0;
    }
    vec3 dn = D - u_beta_dir;
    return 1.0 / (u_gamma * (u_inv_gamma2 / (1.0 + u_beta) + 0.5 * u_beta * dot(dn, dn)));
}

// The camera-frame point (up to scale) that clip-space position R shows: eq 6 inverted.
vec3 camera_frame_from_clip(vec4 clip) {
    return transpose(u_view) * vec3(clip.x / u_proj.x, clip.y / u_proj.y, -clip.w);
}

// Eq 6: R = M_proj * M_view * (Q, 1).
vec4 clip_from_camera_frame(vec3 Q) {
    vec3 v = u_view * Q;
    return vec4(v.x * u_proj.x, v.y * u_proj.y, u_proj.z, -v.z);
}

// Eq 7 in pixels, (0, 0) at the top-left corner, y down.
vec2 pixel_from_clip(vec4 clip) {
    vec2 ndc = clip.xy / clip.w;
    return vec2((ndc.x + 1.0) * 0.5 * u_viewport.x, (1.0 - ndc.y) * 0.5 * u_viewport.y);
}
