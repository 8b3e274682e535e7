// Moving objects (PAPER.md §4): the origin trajectory g(t), its velocity beta(t), the
// object's proper time and spin, the vertex worldline of eq 13 and its retarded time.
// Everything is expressed relative to the camera event (t^, f(t^)) and in terms of the
// light-travel delay d = t^ - t >= 0. The retarded-time iteration runs in double precision:
// an object approaching nearly head-on near c has delays of thousands with F'(d) ~ 1 - v,
// where float32 rounding, amplified by 1/F', would keep eq 15 from ever being met.
// CPU reference: terrell/physics/motion.py, terrell/physics/retarded.py and
// terrell/rasterizer/motion_table.py (the table layout and its interpolation).

#ifdef CONST_u_motion_kind  // a specialised program (rasterizer/programs.py): folded away
const int u_motion_kind = CONST_u_motion_kind;
#else
uniform int u_motion_kind;  // 0 at rest, 1 uniform velocity, 2 tabulated
#endif
uniform dvec3 u_origin_now;       // kind 1: g(t^) - f(t^)
uniform vec3 u_object_velocity;   // kind 1: beta
uniform float u_object_inv_gamma; // kind 1: 1/gamma, formed in float64
uniform double u_proper_time_now; // kind 1: the object's proper time at t^
// kind 2: rows 0 (g - f, tau), 1 (beta, 1/gamma), 2 (spin quaternion), one after another:
// row r's sample i at motion_table[r * u_table_samples + i] (rasterizer/moving.py)
layout(std430, binding = 22) readonly buffer MotionTableData { vec4 motion_table[]; };
uniform int u_table_samples;
uniform double u_table_start;     // delay of sample 0
uniform double u_table_step;      // delay between samples
uniform dvec3 u_table_shift;      // f at the table's frame - f(t^), added to row 0
#ifdef CONST_u_spin_kind  // a specialised program (rasterizer/programs.py): folded away
const int u_spin_kind = CONST_u_spin_kind;
#else
uniform int u_spin_kind;  // 0 fixed (u_rotation), 1 constant spin, 2 tabulated (row 2)
#endif
uniform vec3 u_spin_axis;
uniform float u_spin_rate;        // rad per unit proper time
#ifdef CONST_u_solver  // a specialised program (rasterizer/programs.py): folded away
const int u_solver = CONST_u_solver;
#else
uniform int u_solver;  // 0 closed form, 1 Newton, 2 fixed point (eq 14)
#endif
uniform float u_delta;            // eq 15
uniform int u_max_iterations;

struct MotionState {
    dvec3 origin;     // g(t^ - d) - f(t^)
    vec3 beta;        // dg/dt
    float inv_gamma;  // 1/gamma(t)
    double proper_time;
    // the rates of change with the delay d (d/dd = -d/dt), for Newton's F'(d)
    dvec3 origin_rate;     // -beta, of the interpolant
    vec3 beta_rate;        // -dbeta/dt
    float inv_gamma_rate;  // -d(1/gamma)/dt
};

MotionState motion_at(double d) {
    MotionState m;
    if (u_motion_kind == 2) {
        double u = (d - u_table_start) / u_table_step;
        int i = clamp(int(floor(u)), 0, u_table_samples - 2);
        double s = u - double(i);
        vec4 a0 = motion_table[i];
        vec4 a1 = motion_table[i + 1];
        vec4 b0 = motion_table[u_table_samples + i];
        vec4 b1 = motion_table[u_table_samples + i + 1];
        // Cubic Hermite in d with the exact derivatives at the samples:
        // d(g - f)/dd = -beta, d(tau)/dd = -1/gamma.
        double s2 = s * s;
        double s3 = s2 * s;
        double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        double h10 = s3 - 2.0 * s2 + s;
        double h01 = -2.0 * s3 + 3.0 * s2;
        double h11 = s3 - s2;
        dvec4 m0 = -u_table_step * dvec4(b0);
        dvec4 m1 = -u_table_step * dvec4(b1);
        dvec4 p = h00 * dvec4(a0) + h10 * m0 + h01 * dvec4(a1) + h11 * m1;
        m.origin = p.xyz + u_table_shift;
        m.proper_time = p.w;
        vec4 b = mix(b0, b1, float(s));
        m.beta = b.xyz;
        m.inv_gamma = b.w;
        // the interpolants' derivatives in d (the Hermite basis' derivatives / step)
        double g00 = 6.0 * s2 - 6.0 * s;
        double g10 = 3.0 * s2 - 4.0 * s + 1.0;
        double g11 = 3.0 * s2 - 2.0 * s;
        dvec4 rate = (g00 * (dvec4(a0) - dvec4(a1)) + g10 * m0 + g11 * m1) / u_table_step;
        m.origin_rate = rate.xyz;
        vec4 b_rate = (b1 - b0) / float(u_table_step);
        m.beta_rate = b_rate.xyz;
        m.inv_gamma_rate = b_rate.w;
    } else {
        m.origin = u_origin_now - dvec3(u_object_velocity) * d;
        m.beta = u_object_velocity;
        m.inv_gamma = u_object_inv_gamma;
        m.proper_time = u_proper_time_now - d * double(u_object_inv_gamma);
        m.origin_rate = -dvec3(u_object_velocity);
        m.beta_rate = vec3(0.0);
        m.inv_gamma_rate = 0.0;
    }
    return m;
}

mat3 axis_rotation(vec3 axis, float angle) {
    float c = cos(angle);
    float s = sin(angle);
    vec3 a = axis;
    return mat3(
        c + a.x * a.x * (1.0 - c), a.y * a.x * (1.0 - c) + a.z * s, a.z * a.x * (1.0 - c) - a.y * s,
        a.x * a.y * (1.0 - c) - a.z * s, c + a.y * a.y * (1.0 - c), a.z * a.y * (1.0 - c) + a.x * s,
        a.x * a.z * (1.0 - c) + a.y * s, a.y * a.z * (1.0 - c) - a.x * s, c + a.z * a.z * (1.0 - c));
}

mat3 quaternion_rotation(vec4 q) {  // q = (w, x, y, z)
    float w = q.x, x = q.y, y = q.z, z = q.w;
    return mat3(
        1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y),
        2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x),
        2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y));
}

// The spin R at the object's proper time (its own clock): object frame -> world axes.
mat3 spin_at(double d, MotionState m) {
    if (u_spin_kind == 1) {
        // the angle in double, reduced to one turn before the float trigonometry
        double turns = double(u_spin_rate) * m.proper_time / 6.283185307179586;
        float angle = float(turns - floor(turns)) * 6.2831853;
        return axis_rotation(u_spin_axis, angle) * u_rotation;
    }
    if (u_spin_kind == 2) {
        double u = (d - u_table_start) / u_table_step;
        int i = clamp(int(floor(u)), 0, u_table_samples - 2);
        vec4 q = mix(motion_table[2 * u_table_samples + i],
                     motion_table[2 * u_table_samples + i + 1], float(u - double(i)));
        return quaternion_rotation(normalize(q));
    }
    return u_rotation;
}

// d(R P)/dd of the rotated point RP = R P: constant spin turns at u_spin_rate per unit proper
// time, d tau/dd = -1/gamma; a tabulated spin by the difference of its two samples (a slope
// for Newton's step only: the iteration converges to the root of the exact F either way).
vec3 spin_rate_at(double d, MotionState m, vec3 P, vec3 RP) {
    if (u_spin_kind == 1) {
        return -(u_spin_rate * m.inv_gamma) * cross(u_spin_axis, RP);
    }
    if (u_spin_kind == 2) {
        double u = (d - u_table_start) / u_table_step;
        int i = clamp(int(floor(u)), 0, u_table_samples - 2);
        mat3 r0 = quaternion_rotation(normalize(motion_table[2 * u_table_samples + i]));
        mat3 r1 = quaternion_rotation(normalize(motion_table[2 * u_table_samples + i + 1]));
        return (r1 * P - r0 * P) / float(u_table_step);
    }
    return vec3(0.0);
}

// Eq 13 relative to the camera: h(t) - f = g - f + R P + (1/gamma - 1)(n.RP) n, written as
// - (beta.RP) beta / (1 + 1/gamma), which is stable at beta -> 0 and beta -> 1.
dvec3 emission_offset_d(vec3 P, double d) {
    MotionState m = motion_at(d);
    vec3 RP = spin_at(d, m) * P;
    return m.origin + dvec3(RP - dot(m.beta, RP) / (1.0 + m.inv_gamma) * m.beta);
}

// The same and its rate of change with the delay, dh/dd (= -dh/dt, the point's velocity
// reversed): the derivative of each term of eq 13 (CPU twin: -vertex_velocities in
// terrell/physics/motion.py, which the NumPy solver's Newton uses).
dvec3 emission_offset_and_rate(vec3 P, double d, out dvec3 rate) {
    MotionState m = motion_at(d);
    vec3 RP = spin_at(d, m) * P;
    vec3 RP_rate = spin_rate_at(d, m, P, RP);
    float k_den = 1.0 + m.inv_gamma;
    float k = dot(m.beta, RP) / k_den;  // the contraction term is -k beta
    float k_rate = (dot(m.beta_rate, RP) + dot(m.beta, RP_rate)) / k_den
                   - k * m.inv_gamma_rate / k_den;
    rate = m.origin_rate + dvec3(RP_rate - k_rate * m.beta - k * m.beta_rate);
    return m.origin + dvec3(RP - k * m.beta);
}

vec3 emission_offset(vec3 P, float d) {
    return vec3(emission_offset_d(P, double(d)));
}

// The retarded delay d of object-frame point P: d = |h(t^ - d) - f(t^)| (eq 14, 15), and the
// emission offset r = h(t^ - d) - f(t^) there. Returns d; iterations and convergence through
// out parameters.
float retarded_delay(vec3 P, float d0, out int iterations, out bool converged, out vec3 r_out) {
    iterations = 0;
    converged = false;
    if (u_motion_kind == 0) {
        converged = true;
        r_out = relative_position(P);
        return length(r_out);
    }
    if (u_solver == 0) {
        // Uniform motion, no spin: r(d) = r0 - beta d, |r(d)| = d (PAPER.md §5).
        dvec3 r0 = emission_offset_d(P, 0.0);
        dvec3 beta = dvec3(u_object_velocity);
        double b = dot(beta, r0);
        double c = dot(r0, r0);
        double a = double(u_object_inv_gamma) * double(u_object_inv_gamma);
        double root = sqrt(b * b + a * c);
        iterations = 1;
        converged = true;
        double d = b <= 0.0 ? (root - b) / a : c / (b + root);
        r_out = vec3(r0 - beta * d);
        return float(d);
    }
    // Tabulated motion: the delay window [start, end] provably holds the solution
    // (motion_table.delay_window); guesses and iterates are kept inside it.
    double lo = 0.0;
    double hi = 1.0e30;
    if (u_motion_kind == 2) {
        lo = u_table_start;
        hi = u_table_start + u_table_step * double(u_table_samples - 1);
    }
    double d = clamp(double(d0), lo, hi);
    dvec3 r;
    for (int k = 0; k < u_max_iterations; ++k) {
        iterations = k + 1;
        dvec3 rate;
        r = emission_offset_and_rate(P, d, rate);
        double len = length(r);
        double next;
        if (u_solver == 2) {
            next = len;  // eq 14
        } else {
            // Newton on F(d) = d - |r(d)|: F'(d) = 1 - r^.dr/dd
            double slope = 1.0 - dot(r, rate) / max(len, 1e-30);
            next = d - (d - len) / max(slope, 1e-4);
        }
        next = clamp(next, lo, hi);
        // r at the new delay to first order (its error, |r''| (next - d)^2 / 2 < |r''| delta^2,
        // is far below the iteration's own)
        r += rate * (next - d);
        if (abs(next - d) < double(u_delta)) {  // eq 15
            converged = true;
            r_out = vec3(r);
            return float(next);
        }
        d = next;
    }
    r_out = vec3(r);
    return float(d);
}
