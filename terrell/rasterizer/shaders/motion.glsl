// Moving objects (PAPER.md §4): the origin trajectory g(t), its velocity beta(t), the
// object's proper time and spin, the vertex worldline of eq 13 and its retarded time.
// Everything is expressed relative to the camera event (t^, f(t^)) and in terms of the
// light-travel delay d = t^ - t >= 0. Two paths, chosen per object (rasterizer/moving.py,
// retarded_time.precision): float32 (below) in delays and positions relative to a reference
// the CPU computes in float64, and, with RETARDED_DOUBLE defined (the constant
// u_retarded_double), double precision in absolute delays: an object approaching nearly
// head-on near c has delays of thousands with F'(d) ~ 1 - v, where the float rounding of
// its spread of delays, amplified by 1/F', would keep eq 15 from being met.
// CPU reference: terrell/physics/motion.py, terrell/physics/retarded.py and
// terrell/rasterizer/motion_table.py (the table layout and its interpolation).

#ifdef CONST_u_retarded_double  // rasterizer/programs.py: the fp64 path for this object
#if CONST_u_retarded_double != 0
#define RETARDED_DOUBLE
#endif
#endif

#ifdef CONST_u_motion_kind  // a specialised program (rasterizer/programs.py): folded away
const int u_motion_kind = CONST_u_motion_kind;
#else
uniform int u_motion_kind;  // 0 at rest, 1 uniform velocity, 2 tabulated
#endif
#ifdef CONST_u_spin_kind  // a specialised program (rasterizer/programs.py): folded away
const int u_spin_kind = CONST_u_spin_kind;
#else
uniform int u_spin_kind;  // 0 fixed (u_rotation), 1 constant spin, 2 tabulated (row 2)
#endif
#ifdef CONST_u_solver  // a specialised program (rasterizer/programs.py): folded away
const int u_solver = CONST_u_solver;
#else
uniform int u_solver;  // 0 closed form, 1 Newton, 2 fixed point (eq 14)
#endif
uniform float u_delta;            // eq 15
uniform int u_max_iterations;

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

// Kind 2's motion table: the objects' tables share one texel array (rasterizer/moving.py,
// MovingObjects.tables), this object's from element u_table_first on.
uniform int u_table_first;
#define TABLE(i) FETCH(u_motion_table, u_table_first + (i))

#ifdef RETARDED_DOUBLE
// ---- double path -------------------------------------------------------------------------
uniform dvec3 u_origin_now;       // kind 1: g(t^) - f(t^)
uniform vec3 u_object_velocity;   // kind 1: beta
uniform float u_object_inv_gamma; // kind 1: 1/gamma, formed in float64
uniform double u_proper_time_now; // kind 1: the object's proper time at t^
// kind 2: rows 0 (g - f, tau), 1 (beta, 1/gamma), 2 (spin quaternion), one after another:
// row r's sample i at TABLE(r * u_table_samples + i) (rasterizer/moving.py)
layout(binding = 18) uniform sampler2D u_motion_table;  // a texel array (texel_arrays.glsl)
uniform int u_table_samples;
uniform double u_table_start;     // delay of sample 0
uniform double u_table_step;      // delay between samples
uniform dvec3 u_table_shift;      // f at the table's frame - f(t^), added to row 0
uniform vec3 u_spin_axis;
uniform float u_spin_rate;        // rad per unit proper time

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
        vec4 a0 = TABLE(i);
        vec4 a1 = TABLE(i + 1);
        vec4 b0 = TABLE(u_table_samples + i);
        vec4 b1 = TABLE(u_table_samples + i + 1);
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
        vec4 q = mix(TABLE(2 * u_table_samples + i),
                     TABLE(2 * u_table_samples + i + 1), float(u - double(i)));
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
        mat3 r0 = quaternion_rotation(normalize(TABLE(2 * u_table_samples + i)));
        mat3 r1 = quaternion_rotation(normalize(TABLE(2 * u_table_samples + i + 1)));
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

#else
// ---- float32 path (the default: rasterizer/moving.py's precision choice) ----------------
// Every quantity is relative to a reference chosen per object and frame on the CPU in
// float64: the delay d = d_ref + x, with d_ref the origin's retarded delay, and the emission
// offset r = r_ref + dr, with r_ref = g(t^ - d_ref) - f(t^). The iteration works on x and dr,
// which are as small as the object's spread of delays, and the residual of eq 14,
// F = d - |r|, is formed without the cancellation of d against |r|:
//   F(d_ref + x) = x + F_ref - (2 r_ref.dr + |dr|^2) / (|r_ref + dr| + |r_ref|),
// F_ref = d_ref - |r_ref| from the CPU. A tabulated motion's row 0 is stored relative to one
// of its samples (MotionTable.relative_data), so the interpolant's rounding is also that of
// differences. CPU twin: terrell/rasterizer/motion_table.py (MotionTable.state_at) and
// rasterizer/moving.py (the reference); tolerance: RETARDED_SINGLE_* in terrell/tolerances.py.
uniform vec3 u_origin_now;        // kind 1: g(t^) - f(t^) (the closed form's start)
uniform vec3 u_object_velocity;   // kind 1: beta
uniform float u_object_inv_gamma; // kind 1: 1/gamma, formed in float64
uniform double u_proper_time_now; // kind 0: a clock at rest shows t (shading.glsl's blink)
uniform float u_ref_delay;        // d_ref
uniform vec3 u_ref_origin;        // r_ref = g(t^ - d_ref) - f(t^)
uniform float u_ref_length;       // |r_ref|, from float64
uniform float u_ref_residual;     // F_ref = d_ref - |r_ref|, from float64
uniform float u_ref_proper_time;  // tau(t^ - d_ref)
uniform float u_ref_spin_phase;   // spin kind 1: rate * tau_ref reduced to [0, 2 pi)
uniform vec2 u_ref_window;        // the delay window relative to d_ref (x in it)
// kind 2: rows as in the double path, row 0 less the sample u_table_base's (g - f, tau)
layout(binding = 18) uniform sampler2D u_motion_table;  // a texel array (texel_arrays.glsl)
uniform int u_table_samples;
uniform float u_table_step;       // delay between samples
uniform int u_ref_index;          // d_ref lies u_ref_fraction after sample u_ref_index
uniform float u_ref_fraction;
uniform vec4 u_table_offset;      // row 0's base + (f at the table's frame - f(t^)) - (r_ref, tau_ref)
uniform vec3 u_spin_axis;
uniform float u_spin_rate;        // rad per unit proper time

struct MotionState {
    vec3 origin;      // g(t^ - d) - f(t^) - r_ref
    vec3 beta;        // dg/dt
    float inv_gamma;  // 1/gamma(t)
    float proper_time;      // tau(t^ - d)
    float proper_time_rel;  // tau(t^ - d) - tau_ref
    // the rates of change with the delay d (d/dd = -d/dt), for Newton's F'(d)
    vec3 origin_rate;     // -beta, of the interpolant
    vec3 beta_rate;       // -dbeta/dt
    float inv_gamma_rate; // -d(1/gamma)/dt
};

// The table interval of delay d_ref + x and the position s in it (s outside [0, 1] beyond
// the table's ends, as in the double path).
int table_interval(float x, out float s) {
    float u = u_ref_fraction + x / u_table_step;
    float whole = floor(u);
    int i0 = u_ref_index + int(whole);
    int i = clamp(i0, 0, u_table_samples - 2);
    s = (u - whole) + float(i0 - i);
    return i;
}

// The motion at delay d_ref + x.
MotionState motion_rel(float x) {
    MotionState m;
    if (u_motion_kind == 2) {
        float s;
        int i = table_interval(x, s);
        vec4 a0 = TABLE(i);
        vec4 a1 = TABLE(i + 1);
        vec4 b0 = TABLE(u_table_samples + i);
        vec4 b1 = TABLE(u_table_samples + i + 1);
        // Cubic Hermite in d with the exact derivatives at the samples (double path)
        float s2 = s * s;
        float s3 = s2 * s;
        float h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        float h10 = s3 - 2.0 * s2 + s;
        float h01 = -2.0 * s3 + 3.0 * s2;
        float h11 = s3 - s2;
        vec4 m0 = -u_table_step * b0;
        vec4 m1 = -u_table_step * b1;
        vec4 p = h00 * a0 + h10 * m0 + h01 * a1 + h11 * m1 + u_table_offset;
        m.origin = p.xyz;
        m.proper_time_rel = p.w;
        m.beta = mix(b0.xyz, b1.xyz, s);
        m.inv_gamma = mix(b0.w, b1.w, s);
        float g00 = 6.0 * s2 - 6.0 * s;
        float g10 = 3.0 * s2 - 4.0 * s + 1.0;
        float g11 = 3.0 * s2 - 2.0 * s;
        vec4 rate = (g00 * (a0 - a1) + g10 * m0 + g11 * m1) / u_table_step;
        m.origin_rate = rate.xyz;
        vec4 b_rate = (b1 - b0) / u_table_step;
        m.beta_rate = b_rate.xyz;
        m.inv_gamma_rate = b_rate.w;
    } else {
        m.origin = -u_object_velocity * x;
        m.beta = u_object_velocity;
        m.inv_gamma = u_object_inv_gamma;
        m.proper_time_rel = -x * u_object_inv_gamma;
        m.origin_rate = -u_object_velocity;
        m.beta_rate = vec3(0.0);
        m.inv_gamma_rate = 0.0;
    }
    m.proper_time = u_ref_proper_time + m.proper_time_rel;
    return m;
}

// The motion at delay d (the draw stages' interface; the origin relative to r_ref).
MotionState motion_at(float d) {
    return motion_rel(d - u_ref_delay);
}

mat3 spin_rel(float x, MotionState m) {
    if (u_spin_kind == 1) {
        float turns = (u_ref_spin_phase + u_spin_rate * m.proper_time_rel) / 6.2831853;
        return axis_rotation(u_spin_axis, (turns - floor(turns)) * 6.2831853) * u_rotation;
    }
    if (u_spin_kind == 2) {
        float s;
        int i = table_interval(x, s);
        vec4 q = mix(TABLE(2 * u_table_samples + i),
                     TABLE(2 * u_table_samples + i + 1), s);
        return quaternion_rotation(normalize(q));
    }
    return u_rotation;
}

// The spin R at the object's proper time (its own clock) at delay d: object frame -> world.
mat3 spin_at(float d, MotionState m) {
    return spin_rel(d - u_ref_delay, m);
}

// d(R P)/dd of the rotated point RP (double path's spin_rate_at).
vec3 spin_rate_rel(float x, MotionState m, vec3 P, vec3 RP) {
    if (u_spin_kind == 1) {
        return -(u_spin_rate * m.inv_gamma) * cross(u_spin_axis, RP);
    }
    if (u_spin_kind == 2) {
        float s;
        int i = table_interval(x, s);
        mat3 r0 = quaternion_rotation(normalize(TABLE(2 * u_table_samples + i)));
        mat3 r1 = quaternion_rotation(normalize(TABLE(2 * u_table_samples + i + 1)));
        return (r1 * P - r0 * P) / u_table_step;
    }
    return vec3(0.0);
}

// Eq 13 relative to the reference: h(t^ - d_ref - x) - f - r_ref, and its rate dh/dd.
vec3 emission_offset_rel_and_rate(vec3 P, float x, out vec3 rate) {
    MotionState m = motion_rel(x);
    vec3 RP = spin_rel(x, m) * P;
    vec3 RP_rate = spin_rate_rel(x, m, P, RP);
    float k_den = 1.0 + m.inv_gamma;
    float k = dot(m.beta, RP) / k_den;  // the contraction term is -k beta
    float k_rate = (dot(m.beta_rate, RP) + dot(m.beta, RP_rate)) / k_den
                   - k * m.inv_gamma_rate / k_den;
    rate = m.origin_rate + RP_rate - k_rate * m.beta - k * m.beta_rate;
    return m.origin + (RP - k * m.beta);
}

// h(t^ - d) - f(t^) of object-frame point P.
vec3 emission_offset(vec3 P, float d) {
    vec3 rate;
    return u_ref_origin + emission_offset_rel_and_rate(P, d - u_ref_delay, rate);
}

// The retarded delay d of object-frame point P: d = |h(t^ - d) - f(t^)| (eq 14, 15), and the
// emission offset r = h(t^ - d) - f(t^) there, in float32 relative to the reference. Eq 15's
// test is |x_{k+1} - x_k| < delta, or below what float32 resolves (the step F's rounding
// makes) where delta is finer than that.
float retarded_delay(vec3 P, float d0, out int iterations, out bool converged, out vec3 r_out) {
    iterations = 0;
    converged = false;
    if (u_motion_kind == 0) {
        converged = true;
        r_out = relative_position(P);
        return length(r_out);
    }
    if (u_solver == 0) {
        // Uniform motion, no spin: r(d) = r0 - beta d, |r(d)| = d (PAPER.md §5); the root
        // taken in the form without cancellation, so float keeps its relative precision.
        vec3 RP = u_rotation * P;
        vec3 beta = u_object_velocity;
        vec3 r0 = u_origin_now + (RP - dot(beta, RP) / (1.0 + u_object_inv_gamma) * beta);
        float b = dot(beta, r0);
        float c = dot(r0, r0);
        float a = u_object_inv_gamma * u_object_inv_gamma;
        float root = sqrt(b * b + a * c);
        iterations = 1;
        converged = true;
        float d = b <= 0.0 ? (root - b) / a : c / (b + root);
        r_out = r0 - beta * d;
        return d;
    }
    float lo = u_ref_window.x;
    float hi = u_ref_window.y;
    float x = clamp(d0 - u_ref_delay, lo, hi);
    vec3 dr;
    for (int k = 0; k < u_max_iterations; ++k) {
        iterations = k + 1;
        vec3 rate;
        dr = emission_offset_rel_and_rate(P, x, rate);
        vec3 r = u_ref_origin + dr;
        float len = length(r);
        // |r| - |r_ref| = (r + r_ref).dr / (|r| + |r_ref|): no cancellation
        float F = x + u_ref_residual - dot(r + u_ref_origin, dr) / (len + u_ref_length);
        float next;
        float slope = 1.0;  // eq 14: d_{k+1} = |r(d_k)|
        if (u_solver != 2) {
            slope = max(1.0 - dot(r, rate) / max(len, 1e-30), 1e-4);
        }
        next = clamp(x - F / slope, lo, hi);
        dr += rate * (next - x);  // r at the new delay to first order (double path)
        // what float32 resolves: the step that the rounding of F (a few ulps of x and dr)
        // makes
        float resolution = 4.8e-7 * (abs(x) + length(dr)) / slope;
        if (abs(next - x) < max(u_delta, resolution)) {  // eq 15
            converged = true;
            r_out = u_ref_origin + dr;
            return u_ref_delay + next;
        }
        x = next;
    }
    r_out = u_ref_origin + dr;
    return u_ref_delay + x;
}
#endif  // RETARDED_DOUBLE
