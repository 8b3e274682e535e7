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
        m.origin = p.xyz;
        m.proper_time = p.w;
        vec4 b = mix(b0, b1, float(s));
        m.beta = b.xyz;
        m.inv_gamma = b.w;
    } else {
        m.origin = u_origin_now - dvec3(u_object_velocity) * d;
        m.beta = u_object_velocity;
        m.inv_gamma = u_object_inv_gamma;
        m.proper_time = u_proper_time_now - d * double(u_object_inv_gamma);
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

// Eq 13 relative to the camera: h(t) - f = g - f + R P + (1/gamma - 1)(n.RP) n, written as
// - (beta.RP) beta / (1 + 1/gamma), which is stable at beta -> 0 and beta -> 1.
dvec3 emission_offset_d(vec3 P, double d) {
    MotionState m = motion_at(d);
    vec3 RP = spin_at(d, m) * P;
    return m.origin + dvec3(RP - dot(m.beta, RP) / (1.0 + m.inv_gamma) * m.beta);
}

vec3 emission_offset(vec3 P, float d) {
    return vec3(emission_offset_d(P, double(d)));
}

// The retarded delay d of object-frame point P: d = |h(t^ - d) - f(t^)| (eq 14, 15).
// Returns d; iterations and convergence through out parameters.
float retarded_delay(vec3 P, float d0, out int iterations, out bool converged) {
    iterations = 0;
    converged = false;
    if (u_motion_kind == 0) {
        converged = true;
        return length(relative_position(P));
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
        return float(b <= 0.0 ? (root - b) / a : c / (b + root));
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
    for (int k = 0; k < u_max_iterations; ++k) {
        iterations = k + 1;
        dvec3 r = emission_offset_d(P, d);
        double len = length(r);
        double next;
        if (u_solver == 2) {
            next = len;  // eq 14
        } else {
            // Newton on F(d) = d - |r(d)|; F'(d) = 1 + r^.dh/dt, dh/dt by a difference.
            double eps = 1e-4 * (1.0 + d);
            dvec3 velocity = (r - emission_offset_d(P, d + eps)) / eps;
            double slope = 1.0 + dot(r, velocity) / max(len, 1e-30);
            next = d - (d - len) / max(slope, 1e-4);
        }
        next = clamp(next, lo, hi);
        if (abs(next - d) < double(u_delta)) {  // eq 15
            converged = true;
            return float(next);
        }
        d = next;
    }
    return float(d);
}
