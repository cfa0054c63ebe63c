/*
 * FTLMPlantNative: the flexible two-link manipulator of ftlm_plant as a native
 * FMI 2.0 / 3.0 FMU for co-simulation and Model Exchange (no Python needed at load
 * time), with the pythonfmu FTLMPlant's variables (fmu_src/plant_io.py): every
 * parameter of ftlm_plant.PlantParameters, the measured outputs and the *_true
 * outputs, then the accelerations (the derivatives of Model Exchange).
 *
 * Model Exchange: the continuous states are x (the *_true outputs), their derivatives
 * the velocities and the accelerations of the same function the RK4 stepper calls
 * (accelerations, with the same deadzone, saturation and friction: hub_torques), the
 * friction at the current velocities (the stepper holds it over a step). The sensor
 * models are sampled at the communication steps: Model Exchange refuses them.
 *
 * Same equations as ftlm_plant.dynamics.make_fast_accelerations (docs/plant.md,
 * "Fast solve"), the same classical RK4 and Coulomb friction as
 * ftlm_plant.stepper.Plant.step, and the same sensor models as
 * ftlm_plant.sensors.Sensors (encoder quantisation, strain-gauge noise from
 * ftlm_plant.noise: xoshiro256** seeded by splitmix64, Marsaglia's polar method;
 * velocity filters discretised in closed form), written with the same
 * floating-point operations in the same order. Built without -ffast-math and
 * without FMA contraction, and with the libm Python's math module calls (exp,
 * expm1, log, sin, cos, tanh; sqrt is correctly rounded everywhere), it gives
 * the Python plant's floats bit for bit.
 */
#include <stdint.h>

typedef struct {
    /* lumped constants (ftlm_plant.dynamics.model_constants) */
    double inv_J_hub1, inv_J_hub2, A, J2, h, Ks1, Ks2, B1, B2, B_link1, B_link2, L1, L2;
    /* actuator (per joint) */
    double b_r[2], b_l[2], slope[2], tau_max[2];
    int saturation, substeps;
    /* Coulomb friction -Fc tanh(theta'/v) on the hubs (Plant._friction); off if both Fc are 0 */
    int friction;
    double coulomb[2], coulomb_v;
    /* state: theta1, alpha1, theta2, alpha2, dtheta1, dalpha1, dtheta2, dalpha2 */
    double x[8];
    double applied[2];
    /* ---- sensor models (ftlm_plant.sensors.Sensors); sensors = realism_enabled ---- */
    int sensors, quantised, noisy, enc_filter, def_filter;
    double resolution[2];       /* encoder resolution at joints 1, 2 [rad] */
    double noise_std[2];        /* strain-gauge noise on alpha1, alpha2 [rad] */
    double enc_wc, def_wc, zeta;
    uint64_t seed;
    uint64_t rng[4];            /* xoshiro256** state (GaussianNoise._s) */
    double filters[4][2];       /* (p, p') per measured position theta1, alpha1, theta2, alpha2 */
    double measured[8];         /* order of x */
    int have_coefficients;      /* Sensors._dt is not None */
    double coefficients_dt;     /* Sensors._dt */
    double enc_k[6], def_k[6];  /* a, b, c, d, e, f of each filter (filter_coefficients) */
} ModelState;

#include "fmi_slave.h"

#define P(name) (inst->values[VR_##name])

static const double PI = 3.141592653589793; /* math.pi */

/* ------------------------------------------------------------ parameter checks */

/* the shortest of %.15g, %.16g, %.17g that reads back as x (-0.9, not -0.90000000000000002) */
static const char *shortest(double x, char buf[32]) {
    int digits;
    for (digits = 15; digits < 17; digits++) {
        snprintf(buf, 32, "%.*g", digits, x);
        if (strtod(buf, NULL) == x) return buf;
    }
    snprintf(buf, 32, "%.17g", x);
    return buf;
}

/* the rules of ftlm_plant.parameters.PlantParameters.validate, in its order */
static const char *rule_failed(Instance *inst, int vr, const char *rule) {
    char value[32];
    snprintf(inst->message, sizeof inst->message, "%s = %s: %s", VARIABLES[vr].name,
             shortest(inst->values[vr], value), rule);
    return inst->message;
}

static const char *check_parameters(Instance *inst) {
    static const int positive[] = {VR_m_link1, VR_m_link2, VR_m_elbow, VR_L1, VR_L2, VR_J_link1, VR_J_link2,
                                   VR_J_hub1, VR_J_hub2, VR_Ks1, VR_Ks2, VR_dz_slope1, VR_dz_slope2,
                                   VR_tau_max1, VR_tau_max2, VR_gear_ratio1, VR_gear_ratio2,
                                   VR_velocity_filter_damping, VR_coulomb_smoothing_velocity};
    static const int sensor_non_negative[] = {VR_encoder_lines, VR_deflection_noise_std1, VR_deflection_noise_std2,
                                              VR_encoder_velocity_cutoff, VR_deflection_velocity_cutoff,
                                              VR_coulomb_friction1, VR_coulomb_friction2};
    static const int non_negative[] = {VR_m_payload, VR_B1, VR_B2, VR_B_link1, VR_B_link2};
    size_t i;
    int vr;
    double seed = P(noise_seed);
    /* the adapter's check first (fmu_src/fmi_adapter.py): a non-finite Real parameter */
    for (vr = 0; vr < N_VARIABLES; vr++) {
        double v = inst->values[vr];
        if (VARIABLES[vr].causality == 2 && VARIABLES[vr].type == 0 && !finite_value(v)) {
            snprintf(inst->message, sizeof inst->message, "%s = %s is not finite", VARIABLES[vr].name,
                     v != v ? "nan" : v > 0.0 ? "inf" : "-inf");
            return inst->message;
        }
    }
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++)
        if (!(inst->values[positive[i]] > 0.0)) return rule_failed(inst, positive[i], "must be > 0");
    for (i = 0; i < sizeof sensor_non_negative / sizeof sensor_non_negative[0]; i++)
        if (!(inst->values[sensor_non_negative[i]] >= 0.0))
            return rule_failed(inst, sensor_non_negative[i], "must be >= 0");
    if (!(seed >= 0.0 && seed == floor(seed) && seed < 9223372036854775808.0))
        return rule_failed(inst, VR_noise_seed, "must be an integer value in [0, 2^63)");
    for (i = 0; i < sizeof non_negative / sizeof non_negative[0]; i++)
        if (!(inst->values[non_negative[i]] >= 0.0)) return rule_failed(inst, non_negative[i], "must be >= 0");
    if (!(0.0 <= P(lc2) && P(lc2) <= P(L2))) {  /* 0: link 2 balanced about joint 2 (h = L1 m_payload L2) */
        char value[32], limit[32];
        snprintf(inst->message, sizeof inst->message, "lc2 = %s: must be in [0, L2] with L2 = %s",
                 shortest(P(lc2), value), shortest(P(L2), limit));
        return inst->message;
    }
    if (!(P(J_link2) >= P(m_link2) * (P(lc2) * P(lc2)))) {
        char value[32], limit[32];
        snprintf(inst->message, sizeof inst->message,
                 "J_link2 = %s: must be >= m_link2*lc2^2 = %s (parallel-axis theorem)", shortest(P(J_link2), value),
                 shortest(P(m_link2) * (P(lc2) * P(lc2)), limit));
        return inst->message;
    }
    if (!(P(b_r1) >= 0.0)) return rule_failed(inst, VR_b_r1, "must be >= 0 (b_l <= 0 <= b_r)");
    if (!(P(b_l1) <= 0.0)) return rule_failed(inst, VR_b_l1, "must be <= 0 (b_l <= 0 <= b_r)");
    if (!(P(b_r2) >= 0.0)) return rule_failed(inst, VR_b_r2, "must be >= 0 (b_l <= 0 <= b_r)");
    if (!(P(b_l2) <= 0.0)) return rule_failed(inst, VR_b_l2, "must be <= 0 (b_l <= 0 <= b_r)");
    if (!(P(substeps) >= 1.0)) {
        snprintf(inst->message, sizeof inst->message, "substeps = %d: must be an int >= 1", (int)P(substeps));
        return inst->message;
    }
    return NULL;
}

/* ------------------------------------------------------------ noise (ftlm_plant.noise) */

static uint64_t rotate_left(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

/* GaussianNoise.__init__: four splitmix64 outputs from the seed */
static void noise_init(uint64_t s[4], uint64_t seed) {
    uint64_t counter = seed;
    int i;
    for (i = 0; i < 4; i++) {
        uint64_t z;
        counter += 0x9E3779B97F4A7C15u;
        z = counter;
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
        s[i] = z ^ (z >> 31);
    }
}

/* GaussianNoise.next_u64: xoshiro256** */
static uint64_t noise_next(uint64_t s[4]) {
    uint64_t result = rotate_left(s[1] * 5u, 7) * 9u;
    uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotate_left(s[3], 45);
    return result;
}

/* GaussianNoise.uniform_pm1: the top 53 bits scaled to [-1, 1), exactly */
static double noise_uniform(uint64_t s[4]) { return (double)(noise_next(s) >> 11) * 0x1p-52 - 1.0; }

/* GaussianNoise.normal_pair: Marsaglia's polar method */
static void noise_normal_pair(uint64_t s[4], double *w1, double *w2) {
    double u, v, q, f;
    do {
        u = noise_uniform(s);
        v = noise_uniform(s);
        q = u * u + v * v;
    } while (!(0.0 < q && q < 1.0));
    f = sqrt(-2.0 * log(q) / q);
    *w1 = u * f;
    *w2 = v * f;
}

/* ------------------------------------------------------------ sensors (ftlm_plant.sensors) */

/* quantise: resolution * round(angle / resolution). Python's round() is half-to-even
   (nearbyint in the default rounding mode) and returns an int, so a -0.0 count is +0 */
static double quantise(double angle, double resolution) {
    double count = nearbyint(angle / resolution);
    if (count == 0.0) count = 0.0;
    return resolution * count;
}

/* filter_coefficients: a, b, c, d (Ad) and e, f (Bd) of the exact ZOH discretisation */
static void filter_coefficients(double wc, double zeta, double dt, double k[6]) {
    double sigma = zeta * wc, cos_part, sin_part, a, c, d;
    if (zeta < 1.0) {
        double wd = wc * sqrt((1.0 - zeta) * (1.0 + zeta));
        double decay = exp(-sigma * dt);
        cos_part = decay * cos(wd * dt);
        sin_part = decay * (sin(wd * dt) / wd);
    } else if (zeta == 1.0) {
        double decay = exp(-sigma * dt);
        cos_part = decay;
        sin_part = decay * dt;
    } else {
        double wh = wc * sqrt((zeta - 1.0) * (zeta + 1.0));
        double slow = exp(-(wc * wc) / (sigma + wh) * dt);
        double m = expm1(-2.0 * wh * dt);
        cos_part = slow * (2.0 + m) * 0.5;
        sin_part = -slow * m / (2.0 * wh);
    }
    a = cos_part + sigma * sin_part;
    c = -(wc * wc) * sin_part;
    d = cos_part - sigma * sin_part;
    k[0] = a;
    k[1] = sin_part;
    k[2] = c;
    k[3] = d;
    k[4] = 1.0 - a;
    k[5] = -c;
}

/* Sensors._positions: quantised hub angles, noisy deflections */
static void measured_positions(ModelState *m, double pos[4]) {
    pos[0] = m->x[0];
    pos[1] = m->x[1];
    pos[2] = m->x[2];
    pos[3] = m->x[3];
    if (m->quantised) {
        pos[0] = quantise(pos[0], m->resolution[0]);
        pos[2] = quantise(pos[2], m->resolution[1]);
    }
    if (m->noisy) {
        double w1, w2;
        noise_normal_pair(m->rng, &w1, &w2);
        pos[1] += m->noise_std[0] * w1;
        pos[3] += m->noise_std[1] * w2;
    }
}

/* Sensors.reset: new generator from the seed, filters at rest at the first measured positions */
static void sensors_reset(ModelState *m) {
    double pos[4];
    int k;
    noise_init(m->rng, m->seed);
    measured_positions(m, pos);
    for (k = 0; k < 4; k++) {
        m->filters[k][0] = pos[k];
        m->filters[k][1] = 0.0;
        m->measured[k] = pos[k];
        m->measured[4 + k] = m->x[4 + k];
    }
    if (m->enc_filter) m->measured[4] = m->measured[6] = 0.0;
    if (m->def_filter) m->measured[5] = m->measured[7] = 0.0;
}

/* one filter step of Sensors.update: p' out, (p, p') advanced with input u held */
static double filter_step(const double k[6], double state[2], double u) {
    double p = state[0], v = state[1];
    double rate = k[2] * p + k[3] * v + k[5] * u;
    state[0] = k[0] * p + k[1] * v + k[4] * u;
    state[1] = rate;
    return rate;
}

/* Sensors.update: the measurement at the end of a step of length dt */
static void sensors_update(ModelState *m, double dt) {
    double pos[4];
    double *out = m->measured;
    measured_positions(m, pos);
    /* a master's dt = t_next - t varies in the last bits: re-discretise only for a real change */
    if (!m->have_coefficients ||
        (dt != m->coefficients_dt && fabs(dt - m->coefficients_dt) > 1e-9 * m->coefficients_dt)) {
        if (m->enc_filter) filter_coefficients(m->enc_wc, m->zeta, dt, m->enc_k);
        if (m->def_filter) filter_coefficients(m->def_wc, m->zeta, dt, m->def_k);
        m->coefficients_dt = dt;
        m->have_coefficients = 1;
    }
    out[0] = pos[0];
    out[1] = pos[1];
    out[2] = pos[2];
    out[3] = pos[3];
    out[4] = m->x[4];
    out[5] = m->x[5];
    out[6] = m->x[6];
    out[7] = m->x[7];
    if (m->enc_filter) {
        out[4] = filter_step(m->enc_k, m->filters[0], pos[0]);
        out[6] = filter_step(m->enc_k, m->filters[2], pos[2]);
    }
    if (m->def_filter) {
        out[5] = filter_step(m->def_k, m->filters[1], pos[1]);
        out[7] = filter_step(m->def_k, m->filters[3], pos[3]);
    }
}

/* ------------------------------------------------------------ configuration */

static const char *model_configure(Instance *inst) {
    ModelState *m = &inst->m;
    double m_beyond_1;
    const char *problem = check_parameters(inst);
    if (problem) return problem;
    m_beyond_1 = P(m_elbow) + P(m_link2) + P(m_payload);
    m->inv_J_hub1 = 1.0 / P(J_hub1);
    m->inv_J_hub2 = 1.0 / P(J_hub2);
    m->A = P(J_link1) + m_beyond_1 * (P(L1) * P(L1));
    m->J2 = P(J_link2) + P(m_payload) * (P(L2) * P(L2));
    m->h = P(L1) * (P(m_link2) * P(lc2) + P(m_payload) * P(L2));
    m->Ks1 = P(Ks1); m->Ks2 = P(Ks2);
    m->B1 = P(B1); m->B2 = P(B2); m->B_link1 = P(B_link1); m->B_link2 = P(B_link2);
    m->L1 = P(L1); m->L2 = P(L2);
    m->b_r[0] = P(b_r1); m->b_l[0] = P(b_l1); m->slope[0] = P(dz_slope1); m->tau_max[0] = P(tau_max1);
    m->b_r[1] = P(b_r2); m->b_l[1] = P(b_l2); m->slope[1] = P(dz_slope2); m->tau_max[1] = P(tau_max2);
    m->saturation = P(saturation_enabled) != 0.0;
    m->substeps = (int)P(substeps);
    m->friction = P(coulomb_friction1) > 0.0 || P(coulomb_friction2) > 0.0;
    m->coulomb[0] = P(coulomb_friction1);
    m->coulomb[1] = P(coulomb_friction2);
    m->coulomb_v = P(coulomb_smoothing_velocity);
    m->x[0] = P(theta1_0); m->x[1] = P(alpha1_0); m->x[2] = P(theta2_0); m->x[3] = P(alpha2_0);
    m->x[4] = P(dtheta1_0); m->x[5] = P(dalpha1_0); m->x[6] = P(dtheta2_0); m->x[7] = P(dalpha2_0);
    m->applied[0] = 0.0;
    m->applied[1] = 0.0;
    /* sensors: ftlm_plant.sensors.realism_enabled and Sensors.__init__ */
    m->quantised = P(encoder_lines) > 0.0;
    if (m->quantised) {   /* encoder_resolution: 2 pi / (4 lines Kg) */
        m->resolution[0] = 2.0 * PI / (4.0 * P(encoder_lines) * P(gear_ratio1));
        m->resolution[1] = 2.0 * PI / (4.0 * P(encoder_lines) * P(gear_ratio2));
    }
    m->noise_std[0] = P(deflection_noise_std1);
    m->noise_std[1] = P(deflection_noise_std2);
    m->noisy = P(deflection_noise_std1) > 0.0 || P(deflection_noise_std2) > 0.0;
    m->seed = (uint64_t)P(noise_seed);
    m->enc_wc = P(encoder_velocity_cutoff);
    m->def_wc = P(deflection_velocity_cutoff);
    m->zeta = P(velocity_filter_damping);
    m->enc_filter = P(encoder_velocity_cutoff) > 0.0;
    m->def_filter = P(deflection_velocity_cutoff) > 0.0;
    m->sensors = m->quantised || m->noisy || m->enc_filter || m->def_filter;
    m->have_coefficients = 0;
    m->coefficients_dt = 0.0;
    if (m->sensors) sensors_reset(m);
    return NULL;
}

/* ------------------------------------------------------------ dynamics */

/* saturation (if enabled), then the deadzone of paper eq. 2 (ftlm_plant.actuator) */
static double applied_torque(const ModelState *m, int j, double tau) {
    if (m->saturation) {
        if (tau > m->tau_max[j]) tau = m->tau_max[j];
        else if (tau < -m->tau_max[j]) tau = -m->tau_max[j];
    }
    if (tau >= m->b_r[j]) return m->slope[j] * (tau - m->b_r[j]);
    if (tau <= m->b_l[j]) return m->slope[j] * (tau - m->b_l[j]);
    return 0.0;
}

/* The torques on the hubs for commands tau1, tau2 at hub velocities w1, w2: the applied torques
   (saturation, deadzone) into applied, less the Coulomb friction -Fc tanh(w/v) (Plant._friction)
   into u */
static void hub_torques(const ModelState *m, double tau1, double tau2, double w1, double w2, double applied[2],
                        double u[2]) {
    u[0] = applied[0] = applied_torque(m, 0, tau1);
    u[1] = applied[1] = applied_torque(m, 1, tau2);
    if (m->friction) {
        u[0] -= m->coulomb[0] * tanh(w1 / m->coulomb_v);
        u[1] -= m->coulomb[1] * tanh(w2 / m->coulomb_v);
    }
}

/* q'' from M = S^T Dm S (ftlm_plant.dynamics.make_fast_accelerations, same operation order) */
static void accelerations(const ModelState *c, double alpha1, double theta2, double alpha2, double dtheta1,
                          double dalpha1, double dtheta2, double dalpha2, double u1, double u2, double out[4]) {
    double psi = theta2 + alpha2;
    double hc = c->h * cos(psi);
    double s = c->h * sin(psi);
    double dphi1 = dtheta1 + dalpha1;
    double dpsi = dtheta2 + dalpha2;
    double centripetal = s * dphi1 * dphi1;
    double link1 = c->Ks1 * alpha1 + c->B_link1 * dalpha1;
    double link2 = c->Ks2 * alpha2 + c->B_link2 * dalpha2;
    double hub2 = u2 - c->B2 * dtheta2;
    double y_hub1 = u1 - c->B1 * dtheta1 + link1;
    double y_phi1 = (-link1 - hub2 + s * dpsi * (dphi1 + dphi1 + dpsi) + centripetal);
    double y_hub2 = hub2 + link2;
    double y_phi2 = -link2 - centripetal;
    double inv_det = 1.0 / (c->A * c->J2 - hc * hc);
    double dd_hub1 = y_hub1 * c->inv_J_hub1;
    double dd_phi1 = (c->J2 * y_phi1 - hc * y_phi2) * inv_det;
    double dd_phi2 = (c->A * y_phi2 - hc * y_phi1) * inv_det;
    double dd_hub2 = y_hub2 * c->inv_J_hub2;
    out[0] = dd_hub1;
    out[1] = dd_phi1 - dd_hub1;
    out[2] = dd_hub2 - dd_phi1;
    out[3] = dd_phi2 - dd_hub2;
}

static const char *model_step(Instance *inst, double t, double dt) {
    ModelState *m = &inst->m;
    double u[2], u1, u2;
    int n = m->substeps, i;
    double h = dt / n;
    double half = 0.5 * h;
    double sixth = h / 6.0;
    double th1 = m->x[0], al1 = m->x[1], th2 = m->x[2], al2 = m->x[3];
    double w1 = m->x[4], v1 = m->x[5], w2 = m->x[6], v2 = m->x[7];
    double k1[4], k2[4], k3[4], k4[4];
    (void)t;
    /* applied: without the friction, as Plant.applied_torques; the friction from the state at the
       start of the step, held with the torque */
    hub_torques(m, inst->values[VR_tau1], inst->values[VR_tau2], w1, w2, m->applied, u);
    u1 = u[0];
    u2 = u[1];
    for (i = 0; i < n; i++) {
        double p1w, p1v, p2w, p2v, q1w, q1v, q2w, q2v, r1w, r1v, r2w, r2v;
        accelerations(m, al1, th2, al2, w1, v1, w2, v2, u1, u2, k1);
        p1w = w1 + half * k1[0]; p1v = v1 + half * k1[1]; p2w = w2 + half * k1[2]; p2v = v2 + half * k1[3];
        accelerations(m, al1 + half * v1, th2 + half * w2, al2 + half * v2, p1w, p1v, p2w, p2v, u1, u2, k2);
        q1w = w1 + half * k2[0]; q1v = v1 + half * k2[1]; q2w = w2 + half * k2[2]; q2v = v2 + half * k2[3];
        accelerations(m, al1 + half * p1v, th2 + half * p2w, al2 + half * p2v, q1w, q1v, q2w, q2v, u1, u2, k3);
        r1w = w1 + h * k3[0]; r1v = v1 + h * k3[1]; r2w = w2 + h * k3[2]; r2v = v2 + h * k3[3];
        accelerations(m, al1 + h * q1v, th2 + h * q2w, al2 + h * q2v, r1w, r1v, r2w, r2v, u1, u2, k4);
        th1 += sixth * (w1 + 2.0 * (p1w + q1w) + r1w);
        al1 += sixth * (v1 + 2.0 * (p1v + q1v) + r1v);
        th2 += sixth * (w2 + 2.0 * (p2w + q2w) + r2w);
        al2 += sixth * (v2 + 2.0 * (p2v + q2v) + r2v);
        w1 += sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]);
        v1 += sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]);
        w2 += sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]);
        v2 += sixth * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]);
    }
    m->x[0] = th1; m->x[1] = al1; m->x[2] = th2; m->x[3] = al2;
    m->x[4] = w1; m->x[5] = v1; m->x[6] = w2; m->x[7] = v2;
    for (i = 0; i < 8; i++)
        if (!finite_value(m->x[i])) return "the plant state became non-finite (diverged)";
    if (m->sensors) sensors_update(m, dt);
    return NULL;
}

/* FTLMPlant.compute_outputs: measured state on the plain names, the truth on *_true */
static const char *model_outputs(Instance *inst) {
    const ModelState *m = &inst->m;
    const double *measured = m->sensors ? m->measured : m->x;
    double phi1 = m->x[0] + m->x[1];
    double phi2 = phi1 + m->x[2] + m->x[3];
    double *v = inst->values;
    v[VR_theta1] = measured[0];
    v[VR_theta2] = measured[2];
    v[VR_dtheta1] = measured[4];
    v[VR_dtheta2] = measured[6];
    v[VR_alpha1] = measured[1];
    v[VR_alpha2] = measured[3];
    v[VR_dalpha1] = measured[5];
    v[VR_dalpha2] = measured[7];
    /* co-simulation: the torques held over the last step (Plant.applied_torques); Model Exchange:
       those of the current inputs (a non-finite one is refused by the get, naming it) */
    if (inst->model_exchange && finite_value(v[VR_tau1]) && finite_value(v[VR_tau2])) {
        v[VR_tau1_applied] = applied_torque(m, 0, v[VR_tau1]);
        v[VR_tau2_applied] = applied_torque(m, 1, v[VR_tau2]);
    } else {
        v[VR_tau1_applied] = m->applied[0];
        v[VR_tau2_applied] = m->applied[1];
    }
    v[VR_tip_x] = m->L1 * cos(phi1) + m->L2 * cos(phi2);
    v[VR_tip_y] = m->L1 * sin(phi1) + m->L2 * sin(phi2);
    v[VR_theta1_true] = m->x[0];
    v[VR_theta2_true] = m->x[2];
    v[VR_dtheta1_true] = m->x[4];
    v[VR_dtheta2_true] = m->x[6];
    v[VR_alpha1_true] = m->x[1];
    v[VR_alpha2_true] = m->x[3];
    v[VR_dalpha1_true] = m->x[5];
    v[VR_dalpha2_true] = m->x[7];
    if (inst->model_exchange && non_finite_input(inst) < 0) {   /* the accelerations at this state and input */
        double dx[MODEL_CONTINUOUS_STATES];
        return model_derivatives(inst, dx);
    }
    return NULL;
}

/* ------------------------------------------------------------ Model Exchange */

/* The sensor models (quantisation, noise, velocity filters) are discrete-time, updated at each
   communication step: with them on, the plant is co-simulation only. */
static const char *model_exchange_refused(Instance *inst) {
    static const int sensor_parameters[] = {VR_encoder_lines, VR_deflection_noise_std1, VR_deflection_noise_std2,
                                            VR_encoder_velocity_cutoff, VR_deflection_velocity_cutoff};
    size_t i;
    for (i = 0; i < sizeof sensor_parameters / sizeof sensor_parameters[0]; i++) {
        int vr = sensor_parameters[i];
        if (inst->values[vr] != 0.0) {
            char value[32];
            snprintf(inst->message, sizeof inst->message,
                     "%s = %s: the sensor models are sampled at the communication steps (co-simulation only); "
                     "Model Exchange needs encoder_lines, deflection_noise_std1/2 and the velocity cutoffs at 0",
                     VARIABLES[vr].name, shortest(inst->values[vr], value));
            return inst->message;
        }
    }
    return NULL;
}

static void model_get_states(const Instance *inst, double x[]) { memcpy(x, inst->m.x, sizeof inst->m.x); }

static void model_set_states(Instance *inst, const double x[]) { memcpy(inst->m.x, x, sizeof inst->m.x); }

/* x' = (q', q''): q'' from accelerations (the stepper's function) with the torques of hub_torques
   at the current inputs and velocities */
static const char *model_derivatives(Instance *inst, double dx[]) {
    const ModelState *m = &inst->m;
    const double *x = m->x;
    double applied[2], u[2], dd[4];
    int k;
    hub_torques(m, inst->values[VR_tau1], inst->values[VR_tau2], x[4], x[6], applied, u);
    accelerations(m, x[1], x[2], x[3], x[4], x[5], x[6], x[7], u[0], u[1], dd);
    for (k = 0; k < 4; k++) {
        dx[k] = x[4 + k];
        dx[4 + k] = dd[k];
    }
    for (k = 0; k < MODEL_CONTINUOUS_STATES; k++) inst->values[DERIVATIVE_VRS[k]] = dx[k];
    return NULL;
}
