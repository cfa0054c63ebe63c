/*
 * FixedTimeControllerNative: the paper's neural-network fixed-time law (Section 3, eqs.
 * 10-15, 22, 32-33; docs/controller.md) as a native FMI 2.0 co-simulation FMU, a drop-in
 * for the pythonfmu FixedTimeController (same variables, value references, defaults,
 * diagnostics, barrier guard, variant and FMU state).
 *
 * Bit-identical to ftlm_controller as the pythonfmu FMU drives it: every function below
 * names the Python it repeats, and repeats its IEEE operations in the same order (built
 * with -ffp-contract=off, no fast-math). exp, log1p and cbrt are ftlm_exp, ftlm_log1p and
 * ftlm_cbrt (ieee_math.h, the C form of ftlm_controller/ieee_math.py: the same bits on every
 * platform, whatever its libm); sqrt is IEEE's correctly rounded square root. The sums over the 256 nodes are numpy's pairwise
 * summation (what np.add.reduce does on a contiguous row), the sums of the 9 terms of a
 * half exponent are sequential (np.add.accumulate).
 *
 * Sampling (as the Python FMU): the torque at a communication point is computed from the
 * inputs there (direct feedthrough, lazily at the first get) and held over the step;
 * fmi2DoStep integrates the adaptation laws over [t, t + h] with that compute's Z, f2 held.
 * Unlike the Python FMU, which can only discard, this FMU returns fmi2Error from fmi2DoStep
 * when barrier_guard = 0 and the barrier |f1_i| < k_b_i was violated at the compute; its torque
 * outputs are NaN from then on (readable after the error in the FMI 2.0 build, as FMI 2.0 allows
 * gets for diagnosis), so that a host that ignores every status still sees the stop in its results.
 */
#define N_NODES 256
#define N_TERMS 9                       /* terms of one half exponent (GaussianRBFBank) */
#define BARRIER_SATURATION_FRACTION (1.0 - 1e-3)   /* fixed_time.BARRIER_SATURATION_FRACTION */
#define SERIES_U 1e-4                               /* fixed_time._SERIES_U */

typedef struct {
    /* per joint, as FixedTimeController._joint: kb, kb^2, 2 kb^2, -K11, K12, vartheta1,
       1/2 + mu, the saturation limit; and ._torque: vartheta2, sqrt(vartheta2), K21,
       K21/sqrt(2), K22/4 */
    double kb[2], kb2[2], two_kb2[2], nK11[2], K12[2], v1[2], mu_h[2], lim[2];
    double v2[2], sv2[2], K21[2], c21[2], c22[2];
    double gamma[4], sigma[4];          /* weight rows k: psi_1, psi_2, psi_tau_1, psi_tau_2 */
    int saturate;                       /* barrier_guard = 1 */
    int variant;                        /* 1: the law on y = theta + beta alpha (variants.py) */
    double beta[2], rate[2];            /* rate = beta + gamma */
    int layers, rows_per_layer;         /* m = 2 (xi_1 = xi_2, xi_tau_1 = xi_tau_2) or 4; R = 4 / m */
    double inv_w2[4];                   /* 1/xi^2 of each layer */
    int layer_inputs[4][8];             /* input t of layer j is v[layer_inputs[j][t]] */
    /* adaptive state and the quantities held from the last compute (get_state()) */
    double W[4][N_NODES];
    double Z[4][N_NODES];
    double tau_prev[2], wnorm[4];
    double held_f2[2], held_tau[2], held_nn[4], held_zz[4], held_ww[4];
    int held_valid, fresh;
    double diag[14];                    /* FixedTimeController._diag_row */
    int barrier_status, warned;
    char step_problem[480];             /* barrier_guard = 0 tripped at the last compute */
    /* sampled.py: SampledData and FixedTimeController's implicit solve, ComputationDelay */
    int implicit[2];                    /* discretisation_i = 1 */
    double nJ[2], nB[2], nright[2], nleft[2], nslope[2];   /* nominal hub model */
    double band21[2];                   /* K21 / sqrt(vartheta2) / sqrt(2) */
    double h, hub_beta[2], hub_keep[2]; /* set_sample_period: b/(1 + b B), 1/(1 + b B), b = h/J */
    int delayed;                        /* computation_delay = 1 */
    double applied[2];                  /* ComputationDelay: the torque applied over this step */
} ModelState;

#include "fmi_slave.h"
#include "ieee_math.h"

#define P(name) (inst->values[VR_##name])

/* ------------------------------------------------------------ parameters */
static const char *model_configure(Instance *inst) {
    /* ftlm_controller.gains._FT_RULES: every gain finite and > 0, except mu >= 0 */
    static const int positive[] = {VR_K11_1, VR_K11_2, VR_K12_1, VR_K12_2, VR_K21_1, VR_K21_2, VR_K22_1,
                                   VR_K22_2, VR_vartheta1_1, VR_vartheta1_2, VR_vartheta2_1, VR_vartheta2_2,
                                   VR_Gamma_1, VR_Gamma_2, VR_Gamma_tau_1, VR_Gamma_tau_2, VR_sigma_1,
                                   VR_sigma_2, VR_sigma_tau_1, VR_sigma_tau_2, VR_xi_1, VR_xi_2, VR_xi_tau_1,
                                   VR_xi_tau_2, VR_k_b_1, VR_k_b_2};
    static const int s_idx[8] = {0, 1, 2, 3, 4, 5, 6, 7}, st_idx[8] = {8, 9, 0, 1, 2, 3, 4, 5};
    ModelState *m = &inst->m;
    size_t i;
    int vr, j;
    for (vr = 0; vr < N_VARIABLES; vr++) {
        if (VARIABLES[vr].causality == 2 && VARIABLES[vr].type == 0 && !finite_value(inst->values[vr])) {
            snprintf(inst->message, sizeof inst->message, "%s = %g: must be finite", VARIABLES[vr].name,
                     inst->values[vr]);
            return inst->message;
        }
    }
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++) {
        if (!(inst->values[positive[i]] > 0.0)) {
            snprintf(inst->message, sizeof inst->message, "%s = %.17g: must be > 0", VARIABLES[positive[i]].name,
                     inst->values[positive[i]]);
            return inst->message;
        }
    }
    if (!(P(mu_1) >= 0.0) || !(P(mu_2) >= 0.0)) {
        vr = P(mu_1) >= 0.0 ? VR_mu_2 : VR_mu_1;
        snprintf(inst->message, sizeof inst->message, "%s = %.17g: must be >= 0", VARIABLES[vr].name,
                 inst->values[vr]);
        return inst->message;
    }
    if (P(barrier_guard) != 0.0 && P(barrier_guard) != 1.0) {
        snprintf(inst->message, sizeof inst->message, "barrier_guard = %d: must be 0 (stop) or 1 (saturate)",
                 (int)P(barrier_guard));
        return inst->message;
    }
    /* SampledData.__post_init__ */
    {
        static const int choice[] = {VR_discretisation_1, VR_discretisation_2, VR_computation_delay};
        static const int positive_n[] = {VR_nominal_inertia_1, VR_nominal_inertia_2, VR_nominal_deadzone_slope_1,
                                         VR_nominal_deadzone_slope_2};
        static const int nonneg_n[] = {VR_nominal_damping_1, VR_nominal_damping_2, VR_nominal_deadzone_right_1,
                                       VR_nominal_deadzone_right_2};
        for (i = 0; i < 3; i++) {
            if (inst->values[choice[i]] != 0.0 && inst->values[choice[i]] != 1.0) {
                snprintf(inst->message, sizeof inst->message, "%s = %d: must be %s", VARIABLES[choice[i]].name,
                         (int)inst->values[choice[i]], choice[i] == VR_computation_delay
                         ? "0 (torque from the inputs of the same instant) or 1 (one-sample delay)"
                         : "0 (explicit) or 1 (implicit)");
                return inst->message;
            }
        }
        for (i = 0; i < 4; i++) {
            if (!(inst->values[positive_n[i]] > 0.0)) {
                snprintf(inst->message, sizeof inst->message, "%s = %.17g: must be > 0",
                         VARIABLES[positive_n[i]].name, inst->values[positive_n[i]]);
                return inst->message;
            }
            if (!(inst->values[nonneg_n[i]] >= 0.0)) {
                snprintf(inst->message, sizeof inst->message, "%s = %.17g: must be >= 0",
                         VARIABLES[nonneg_n[i]].name, inst->values[nonneg_n[i]]);
                return inst->message;
            }
        }
        if (!(P(nominal_deadzone_left_1) <= 0.0) || !(P(nominal_deadzone_left_2) <= 0.0)) {
            vr = P(nominal_deadzone_left_1) <= 0.0 ? VR_nominal_deadzone_left_2 : VR_nominal_deadzone_left_1;
            snprintf(inst->message, sizeof inst->message, "%s = %.17g: must be <= 0", VARIABLES[vr].name,
                     inst->values[vr]);
            return inst->message;
        }
    }
    if (P(variant) != 0.0 && P(variant) != 1.0) {
        snprintf(inst->message, sizeof inst->message,
                 "variant = %d: must be 0 (as written) or 1 (composite output)", (int)P(variant));
        return inst->message;
    }
    memset(m, 0, sizeof *m);
    /* FixedTimeController.__init__ */
    {
        const double kb[2] = {P(k_b_1), P(k_b_2)}, K11[2] = {P(K11_1), P(K11_2)}, K12[2] = {P(K12_1), P(K12_2)};
        const double v1[2] = {P(vartheta1_1), P(vartheta1_2)}, mu[2] = {P(mu_1), P(mu_2)};
        const double v2[2] = {P(vartheta2_1), P(vartheta2_2)}, K21[2] = {P(K21_1), P(K21_2)};
        const double K22[2] = {P(K22_1), P(K22_2)};
        for (j = 0; j < 2; j++) {
            m->kb[j] = kb[j];
            m->kb2[j] = kb[j] * kb[j];
            m->two_kb2[j] = 2.0 * (kb[j] * kb[j]);
            m->nK11[j] = -K11[j];
            m->K12[j] = K12[j];
            m->v1[j] = v1[j];
            m->mu_h[j] = 0.5 + mu[j];
            m->lim[j] = BARRIER_SATURATION_FRACTION * kb[j];
            m->v2[j] = v2[j];
            m->sv2[j] = sqrt(v2[j]);
            m->K21[j] = K21[j];
            m->c21[j] = K21[j] / sqrt(2.0);
            m->c22[j] = 0.25 * K22[j];
        }
    }
    m->implicit[0] = P(discretisation_1) != 0.0;
    m->implicit[1] = P(discretisation_2) != 0.0;
    m->delayed = P(computation_delay) != 0.0;
    m->nJ[0] = P(nominal_inertia_1); m->nJ[1] = P(nominal_inertia_2);
    m->nB[0] = P(nominal_damping_1); m->nB[1] = P(nominal_damping_2);
    m->nright[0] = P(nominal_deadzone_right_1); m->nright[1] = P(nominal_deadzone_right_2);
    m->nleft[0] = P(nominal_deadzone_left_1); m->nleft[1] = P(nominal_deadzone_left_2);
    m->nslope[0] = P(nominal_deadzone_slope_1); m->nslope[1] = P(nominal_deadzone_slope_2);
    for (j = 0; j < 2; j++) {
        m->band21[j] = m->K21[j] / m->sv2[j] / sqrt(2.0);
        m->hub_beta[j] = 0.0;
        m->hub_keep[j] = 1.0;
    }
    m->h = 0.0;
    m->gamma[0] = P(Gamma_1); m->gamma[1] = P(Gamma_2); m->gamma[2] = P(Gamma_tau_1); m->gamma[3] = P(Gamma_tau_2);
    m->sigma[0] = P(sigma_1); m->sigma[1] = P(sigma_2); m->sigma[2] = P(sigma_tau_1); m->sigma[3] = P(sigma_tau_2);
    m->saturate = P(barrier_guard) == 1.0;
    m->variant = (int)P(variant);
    /* CompositeOutputController: beta, gamma; the rate weight beta + gamma */
    m->beta[0] = P(beta_1); m->beta[1] = P(beta_2);
    m->rate[0] = P(beta_1) + P(gamma_1); m->rate[1] = P(beta_2) + P(gamma_2);
    /* basis layers: Z_i(S) depends on joint i only through xi_i; shared when the widths agree.
       v = [theta(2), theta'(2), lambda1(2), lambda1'(2), tau_prev(2)], S = v[0:8],
       S_tau = [tau_prev, theta, theta', lambda1] (eqs. 20-21) */
    {
        const double shared_w[2] = {P(xi_1), P(xi_tau_1)};
        const double own_w[4] = {P(xi_1), P(xi_2), P(xi_tau_1), P(xi_tau_2)};
        int shared = P(xi_1) == P(xi_2) && P(xi_tau_1) == P(xi_tau_2);
        m->layers = shared ? 2 : 4;
        m->rows_per_layer = 4 / m->layers;
        for (j = 0; j < m->layers; j++) {
            double xi = shared ? shared_w[j] : own_w[j];
            const int *idx = (j < m->layers / 2) ? s_idx : st_idx;
            int t;
            m->inv_w2[j] = 1.0 / (xi * xi);
            for (t = 0; t < 8; t++) m->layer_inputs[j][t] = idx[t];
        }
    }
    return NULL;
}

/* ------------------------------------------------------------ the basis (rbf.py) */

/* numpy's pairwise summation of a contiguous row (DOUBLE_pairwise_sum in numpy's
   _core/src/umath/loops_utils.h.src, as np.add.reduce calls it): 8 interleaved partial sums
   per block of at most 128, longer rows split in halves at a multiple of 8. */
static double pairwise_sum(const double *a, int n) {
    if (n < 8) {
        double res = -0.0;
        int i;
        for (i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= 128) {
        double r[8], res;
        int i, j;
        for (j = 0; j < 8; j++) r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (j = 0; j < 8; j++) r[j] += a[i + j];
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i];
        return res;
    }
    {
        int n2 = n / 2;
        n2 -= n2 % 8;
        return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
    }
}

/* np.add.reduce(x * y) over 256 nodes: the identity 0 plus the pairwise sum of the products */
static double node_dot(const double *x, const double *y) {
    double p[N_NODES];
    int n;
    for (n = 0; n < N_NODES; n++) p[n] = x[n] * y[n];
    return 0.0 + pairwise_sum(p, N_NODES);
}

/* GaussianRBFBank.bind/evaluate: Z_j = A (x) B (eq. 10). Half h of layer j has inputs
   s_t = S_(4h+t); its exponent at corner a of [-1,1]^4 (eta_t = +1 where bit 3 - t of a is
   set) is the sequential sum of the terms s_t (2w eta_t) (t < 4), s_t^2 (-w), 1 (-4 w),
   w = 1/xi^2; A_a = ftlm_exp(exponent) (ieee_math.exp); z_(16 a + b) = A_a B_b. */
static void evaluate_layers(ModelState *m, const double v[10], const double vv[10]) {
    int j, h, a, b;
    for (j = 0; j < m->layers; j++) {
        const double iw = m->inv_w2[j];
        const double k_lin = 2.0 * iw, k_sq = -iw, k_const = -4.0 * iw;
        double half[2][16];
        for (h = 0; h < 2; h++) {
            const int *idx = &m->layer_inputs[j][4 * h];
            for (a = 0; a < 16; a++) {
                double e = v[idx[0]] * ((a & 8) ? k_lin : -k_lin);
                e = e + v[idx[1]] * ((a & 4) ? k_lin : -k_lin);
                e = e + v[idx[2]] * ((a & 2) ? k_lin : -k_lin);
                e = e + v[idx[3]] * ((a & 1) ? k_lin : -k_lin);
                e = e + vv[idx[0]] * k_sq;
                e = e + vv[idx[1]] * k_sq;
                e = e + vv[idx[2]] * k_sq;
                e = e + vv[idx[3]] * k_sq;
                e = e + 1.0 * k_const;
                half[h][a] = ftlm_exp(e);
            }
        }
        for (a = 0; a < 16; a++)
            for (b = 0; b < 16; b++) m->Z[j][16 * a + b] = half[0][a] * half[1][b];
    }
}

/* psi_k . Z_j(k) for the current weights and the held Z (the products compute sums) */
static void weight_products(ModelState *m, double nn[4]) {
    int k;
    for (k = 0; k < 4; k++) nn[k] = node_dot(m->W[k], m->Z[k / m->rows_per_layer]);
}

/* ------------------------------------------------------------ the law (fixed_time.py) */

static void append(char *buf, size_t size, const char *fmt, ...) {
    size_t used = strlen(buf);
    va_list ap;
    if (used + 1 >= size) return;
    va_start(ap, fmt);
    vsnprintf(buf + used, size - used, fmt, ap);
    va_end(ap);
}

/* sampled.cubic_root: the root r >= 0 of c r^3 + a r = q (cancellation-free Cardano); the one
   root finder of the implicit torque and of the adaptation's backward Euler: swap both together */
static double cubic_root(double c, double a, double q) {
    double p, qq, s, A, B;
    if (q <= 0.0) return 0.0;
    if (c == 0.0) return q / a;
    p = a / c;
    qq = q / c;
    if (p > 1e100) return q / a;
    s = sqrt(0.25 * qq * qq + p * p * p / 27.0);
    A = ftlm_cbrt(0.5 * qq + s);
    B = p / (3.0 * A);
    return qq / (A * A + A * B + B * B);
}

/* FixedTimeController._torque_of: eq. 22 (sign corrected) at f2 = x */
static double torque_of(const ModelState *m, int i, double x, double G, double n_dyn, double n_dz) {
    double s21;
    if (x * x >= m->v2[i]) s21 = x > 0 ? m->c21[i] : -m->c21[i];   /* K21 sgn / sqrt(2) */
    else s21 = m->K21[i] * (x / m->sv2[i]) / sqrt(2.0);
    return -G * x + n_dyn + n_dz - s21 - m->c22[i] * x * x * x;
}

/* sampled.solve_implicit_f2: the root x of x = alpha + gamma DZ(T(x)) on joint i */
static double solve_implicit_f2(const ModelState *m, int i, double alpha, double gamma, double G, double n_dyn,
                                double n_dz) {
    const double sv2 = m->sv2[i], c21 = m->c21[i];
    const double tau = torque_of(m, i, alpha, G, n_dyn, n_dz);
    double brk, k, q, lin, cub, edge, r;
    if (tau > m->nright[i]) brk = m->nright[i];
    else if (tau < m->nleft[i]) brk = m->nleft[i];
    else return alpha;
    k = gamma * m->nslope[i];
    q = alpha + k * ((n_dyn + n_dz) - brk);
    lin = 1.0 + k * G;
    cub = k * m->c22[i];
    edge = lin * sv2 + k * c21 + cub * (sv2 * sv2 * sv2);
    if (q >= edge) return cubic_root(cub, lin, q - k * c21);
    if (q <= -edge) return -cubic_root(cub, lin, -q - k * c21);
    r = cubic_root(cub, lin + k * m->band21[i], fabs(q));
    return q >= 0.0 ? r : -r;
}

/* FixedTimeController.set_sample_period */
static void set_sample_period(ModelState *m, double h) {
    int j;
    if (h == m->h) return;
    for (j = 0; j < 2; j++) {
        const double b = h / m->nJ[j];
        const double keep = 1.0 / (1.0 + b * m->nB[j]);
        m->hub_beta[j] = b * keep;
        m->hub_keep[j] = keep;
    }
    m->h = h;
}

/* FixedTimeController.compute_flat (eqs. 12-15, 22 sign corrected, Remarks 2 and 3).
   Returns 0, 1 when barrier_guard = 0 and the barrier is violated (message in
   m->step_problem), or -1 on a non-finite input sum or torque (message in inst->message). */
static int law_compute(Instance *inst, const double th[2], const double dth[2], const double thd[2],
                       const double dthd[2], const double ddthd[2], double tau_out[2]) {
    ModelState *m = &inst->m;
    double f1[2], f2[2], lam[2] = {0.0, 0.0}, dlam[2] = {0.0, 0.0}, L1[2] = {0.0, 0.0}, gain[2] = {0.0, 0.0};
    double slope[2] = {0.0, 0.0};
    double v[10], vv[10], nn[4], tau[2];
    int status = 0, i, k;
    char *message = m->step_problem;
    message[0] = '\0';
    if (!finite_value(th[0] + th[1] + dth[0] + dth[1] + thd[0] + thd[1] + dthd[0] + dthd[1] + ddthd[0]
                      + ddthd[1])) {
        snprintf(inst->message, sizeof inst->message, "fixed-time controller: non-finite input sum (theta = "
                 "(%.17g, %.17g), dtheta = (%.17g, %.17g))", th[0], th[1], dth[0], dth[1]);
        return -1;
    }
    f1[0] = th[0] - thd[0];                              /* eq. 12 */
    f1[1] = th[1] - thd[1];
    for (i = 0; i < 2; i++) {
        const double e = f1[i], kb = m->kb[i], kb2 = m->kb2[i], nK11 = m->nK11[i], K12 = m->K12[i];
        const double v1 = m->v1[i], mu_h = m->mu_h[i];
        const double ae = fabs(e);
        double ec, e2, u, ratio, L, h, aec, sqrt_L1, D, dg, g, Lsq, bt, dbt;
        if (!(ae < kb)) {
            status = 1;
            append(message, sizeof m->step_problem, "%sbarrier violated on joint %d: |f1_%d| = |%.17g - %.17g| = "
                   "%.17g rad >= k_b_%d = %.17g rad", message[0] ? "; " : "", i + 1, i + 1, th[i], thd[i], ae,
                   i + 1, kb);
            if (!m->saturate) continue;
        }
        ec = e;
        if (m->saturate && ae > m->lim[i]) ec = copysign(m->lim[i], e);
        /* barrier_terms(ec, kb, K11, K12, v1) written out */
        e2 = ec * ec;
        u = e2 / kb2;
        if (u < SERIES_U) ratio = 1.0 + u * (0.5 + u * (1.0 / 3.0 + u * 0.25));
        else ratio = -ftlm_log1p(-u) / u;
        L = 0.5 * u * ratio;                             /* eq. 15 */
        h = sqrt(ratio / m->two_kb2[i]);                 /* L1^(1/2) = |f1| h */
        aec = fabs(ec);
        sqrt_L1 = aec * h;
        if (e2 >= v1) {
            D = e2;
            dg = -kb2 / e2 - 1.0;
        } else {
            D = v1;
            dg = (kb2 - 3.0 * e2) / v1;
        }
        g = ec * (kb2 - e2) / D;
        Lsq = L * L;
        bt = nK11 * g * sqrt_L1 - K12 * g * Lsq;
        if (ec != e) dbt = 0.0;                          /* saturated barrier terms are flat in f1 */
        else dbt = (nK11 * (dg * sqrt_L1 + aec / (2.0 * h * D)) - K12 * (dg * Lsq + 2.0 * L * e2 / D));
        L1[i] = L;
        lam[i] = bt + dthd[i] - mu_h * e;               /* eq. 14 */
        slope[i] = dbt - mu_h;                           /* d lambda1 / d f1 */
        dlam[i] = slope[i] * (dth[i] - dthd[i]) + ddthd[i];   /* lambda1' */
        gain[i] = 0.5 / (kb2 - e2) + 1.0;
    }
    m->barrier_status = status;
    if (status && !m->saturate) {
        m->diag[0] = f1[0];
        m->diag[1] = f1[1];
        m->held_valid = 0;
        return 1;
    }
    /* saturated (barrier_guard = 1): the text goes to model_outputs' warning, not to the step */
    snprintf(inst->message, sizeof inst->message, "%s", message);
    message[0] = '\0';
    f2[0] = dth[0] - lam[0];                             /* eq. 13 */
    f2[1] = dth[1] - lam[1];
    m->held_valid = 0;
    v[0] = th[0]; v[1] = th[1]; v[2] = dth[0]; v[3] = dth[1];
    v[4] = lam[0]; v[5] = lam[1]; v[6] = dlam[0]; v[7] = dlam[1];
    v[8] = m->tau_prev[0]; v[9] = m->tau_prev[1];
    for (k = 0; k < 10; k++) vv[k] = v[k] * v[k];
    evaluate_layers(m, v, vv);                           /* Z(S), Z_tau(S_tau), eq. 10 */
    weight_products(m, nn);                              /* psi_i^T Z_i, psi_tau_i^T Z_tau,i */
    for (k = 0; k < 4; k++) {
        const double *z = m->Z[k / m->rows_per_layer];
        m->held_zz[k] = node_dot(z, z);
    }
    for (k = 0; k < 4; k++) m->held_nn[k] = nn[k];
    for (i = 0; i < 2; i++) {
        double x = f2[i];
        double s21;
        if (m->implicit[i] && m->h > 0.0) {
            /* the f2 terms at the f2 this torque produces one sample later (sampled.py) */
            const double h = m->h, l = slope[i] < 0.0 ? slope[i] : 0.0;
            const double outer = 1.0 - h * l;
            const double alpha = outer * (dth[i] * m->hub_keep[i]) - lam[i] + h * l * dthd[i] - h * ddthd[i];
            /* the networks' outputs at the end of the step (fixed_time.py): s psi.Z - s c |Z|^2 x */
            double G = gain[i], n_out[2];
            int r;
            for (r = 0; r < 2; r++) {
                const int k = r == 0 ? i : 2 + i;
                const double c = h * m->gamma[k];
                const double s = 1.0 / (1.0 + c * m->sigma[k] + c * m->held_ww[k]);
                n_out[r] = s * nn[k];
                G = G + s * c * m->held_zz[k];
            }
            x = solve_implicit_f2(m, i, alpha, outer * m->hub_beta[i], G, n_out[0], n_out[1]);
            tau[i] = torque_of(m, i, x, G, n_out[0], n_out[1]);
            continue;
        }
        if (x * x >= m->v2[i]) s21 = x > 0 ? m->c21[i] : -m->c21[i];   /* K21 sgn / sqrt(2) */
        else s21 = m->K21[i] * (x / m->sv2[i]) / sqrt(2.0);
        tau[i] = (-gain[i] * x + nn[i] + nn[2 + i] - s21 - m->c22[i] * x * x * x);   /* eq. 22 */
    }
    if (!(finite_value(tau[0]) && finite_value(tau[1]))) {
        snprintf(inst->message, sizeof inst->message, "fixed-time controller: non-finite torque (%g, %g) "
                 "(theta = (%.17g, %.17g), dtheta = (%.17g, %.17g))", tau[0], tau[1], th[0], th[1], dth[0], dth[1]);
        return -1;
    }
    m->held_f2[0] = f2[0]; m->held_f2[1] = f2[1];
    m->held_tau[0] = tau[0]; m->held_tau[1] = tau[1];
    m->held_valid = 1;
    m->fresh = 1;
    tau_out[0] = tau[0];
    tau_out[1] = tau[1];
    m->diag[0] = f1[0]; m->diag[1] = f1[1]; m->diag[2] = f2[0]; m->diag[3] = f2[1];
    m->diag[4] = lam[0]; m->diag[5] = lam[1]; m->diag[6] = dlam[0]; m->diag[7] = dlam[1];
    m->diag[8] = L1[0]; m->diag[9] = L1[1];
    m->diag[10] = nn[0]; m->diag[11] = nn[1]; m->diag[12] = nn[2]; m->diag[13] = nn[3];
    return 0;
}

/* FixedTimeController.advance + _set_step: eqs. 32-33 over [t, t + dt] by backward Euler,
   solved exactly (the positive root r of c r^3 + (1 + c sigma) r = |v|, Cardano), with the
   last compute's Z, f2 held; psi_k <- s_k psi_k + f_k Z_j, then tau_prev <- last torque. */
static const char *law_advance(Instance *inst, double dt) {
    ModelState *m = &inst->m;
    int k, n;
    if (!m->held_valid) return "advance before a successful compute: nothing to hold over the step";
    if (dt != m->h) set_sample_period(m, dt);           /* the next compute's implicit solve */
    if (!m->fresh) weight_products(m, m->held_nn);      /* a second advance over the same inputs */
    for (k = 0; k < 4; k++) {
        const double ck = dt * m->gamma[k];
        const double a = 1.0 + ck * m->sigma[k];
        double p = 0.0, p3 = 0.0, cf, vsq, r, sk, fk;
        int linear = ck == 0.0;
        const double *z = m->Z[k / m->rows_per_layer];
        double *w = m->W[k];
        if (!linear) {
            p = a / ck;
            linear = p > 1e100;                          /* c negligible: r = q/a to machine precision */
            p3 = p * p * p / 27.0;
        }
        cf = ck * ((k & 1) ? m->held_f2[1] : m->held_f2[0]);
        /* |v|^2 = |psi - c f2 Z|^2 from |psi|^2, psi.Z and |Z|^2 */
        vsq = m->held_ww[k] - 2.0 * cf * m->held_nn[k] + cf * cf * m->held_zz[k];
        if (!(vsq > 0.0)) {
            r = 0.0;
        } else if (linear) {
            r = sqrt(vsq) / a;
        } else {
            const double qq = sqrt(vsq) / ck;
            const double A = ftlm_cbrt(0.5 * qq + sqrt(0.25 * qq * qq + p3));
            const double B = p / (3.0 * A);
            r = qq / (A * A + A * B + B * B);
        }
        m->wnorm[k] = r;
        m->held_ww[k] = r * r;                           /* |psi_new| = r exactly */
        sk = 1.0 / (a + ck * r * r);
        fk = -sk * cf;
        for (n = 0; n < N_NODES; n++) w[n] = w[n] * sk + z[n] * fk;
    }
    m->fresh = 0;
    m->tau_prev[0] = m->held_tau[0];
    m->tau_prev[1] = m->held_tau[1];
    return NULL;
}

/* ------------------------------------------------------------ FMI hooks (fixed_time_slave.py) */

static void write_diagnostics(Instance *inst) {
    const ModelState *m = &inst->m;
    double *v = inst->values;
    v[VR_f1_1] = m->diag[0]; v[VR_f1_2] = m->diag[1];
    v[VR_f2_1] = m->diag[2]; v[VR_f2_2] = m->diag[3];
    v[VR_lambda1_1] = m->diag[4]; v[VR_lambda1_2] = m->diag[5];
    v[VR_dlambda1_1] = m->diag[6]; v[VR_dlambda1_2] = m->diag[7];
    v[VR_barrier_1] = m->diag[8]; v[VR_barrier_2] = m->diag[9];
    v[VR_nn_dynamics_1] = m->diag[10]; v[VR_nn_dynamics_2] = m->diag[11];
    v[VR_nn_deadzone_1] = m->diag[12]; v[VR_nn_deadzone_2] = m->diag[13];
    v[VR_weight_norm_1] = m->wnorm[0]; v[VR_weight_norm_2] = m->wnorm[1];
    v[VR_weight_tau_norm_1] = m->wnorm[2]; v[VR_weight_tau_norm_2] = m->wnorm[3];
    v[VR_barrier_status] = (double)m->barrier_status;
}

/* the law's ten inputs from the FMU's: CompositeOutputController.fed_output with variant 1 */
static void law_inputs(const Instance *inst, double th[2], double dth[2], double thd[2], double dthd[2],
                       double ddthd[2]) {
    const ModelState *m = &inst->m;
    const double *v = inst->values;
    th[0] = v[VR_theta1]; th[1] = v[VR_theta2]; dth[0] = v[VR_dtheta1]; dth[1] = v[VR_dtheta2];
    thd[0] = v[VR_theta1_ref]; thd[1] = v[VR_theta2_ref]; dthd[0] = v[VR_dtheta1_ref]; dthd[1] = v[VR_dtheta2_ref];
    ddthd[0] = v[VR_ddtheta1_ref]; ddthd[1] = v[VR_ddtheta2_ref];
    if (m->variant == 1) {
        /* y = theta + beta alpha, y' = theta' + (beta + gamma) alpha' */
        th[0] = th[0] + m->beta[0] * v[VR_alpha1];
        th[1] = th[1] + m->beta[1] * v[VR_alpha2];
        dth[0] = dth[0] + m->rate[0] * v[VR_dalpha1];
        dth[1] = dth[1] + m->rate[1] * v[VR_dalpha2];
    }
}

/* ComputationDelay.predict: the law's inputs one step h ahead under the applied torque
   (nominal hub model, backward Euler on the damping; trapezoid rule; reference by Taylor) */
static void predict(const ModelState *m, double h, double th[2], double dth[2], double thd[2], double dthd[2],
                    const double ddthd[2]) {
    const double half_h2 = 0.5 * h * h;
    int i;
    for (i = 0; i < 2; i++) {
        const double tau = m->applied[i];
        double u, b, dth_next;
        if (tau > m->nright[i]) u = m->nslope[i] * (tau - m->nright[i]);
        else if (tau < m->nleft[i]) u = m->nslope[i] * (tau - m->nleft[i]);
        else u = 0.0;
        b = h / m->nJ[i];
        dth_next = (dth[i] + b * u) / (1.0 + b * m->nB[i]);
        th[i] = th[i] + 0.5 * h * (dth[i] + dth_next);
        dth[i] = dth_next;
        thd[i] = thd[i] + h * dthd[i] + half_h2 * ddthd[i];
        dthd[i] = dthd[i] + h * ddthd[i];
    }
}

/* FixedTimeController.compute_outputs: the torque from the inputs of this communication point
   (computation_delay = 1: the torque computed at the last step, ComputationDelay.compute) */
static const char *model_outputs(Instance *inst) {
    ModelState *m = &inst->m;
    double *v = inst->values;
    double th[2], dth[2], thd[2], dthd[2], ddthd[2];
    double tau[2] = {0.0, 0.0};
    int result;
    if (m->delayed) {
        v[VR_tau1] = m->applied[0];
        v[VR_tau2] = m->applied[1];
        write_diagnostics(inst);
        return NULL;
    }
    law_inputs(inst, th, dth, thd, dthd, ddthd);
    inst->message[0] = '\0';
    result = law_compute(inst, th, dth, thd, dthd, ddthd, tau);
    if (result < 0) return inst->message;
    if (result == 1) {
        /* The controller stops driving the arm: zero torque now, NaN from the failing step on
           (model_step, as fixed_time_slave.py) */
        append(m->step_problem, sizeof m->step_problem, " (barrier_guard = 0: stopping, torque outputs NaN "
               "from the refused step on)");
        log_msg(inst, SLAVE_ERROR, "%s", m->step_problem);
    } else if (m->barrier_status && !m->warned) {
        m->warned = 1;
        log_msg(inst, SLAVE_WARNING, "%s (barrier_guard = 1: continuing with a saturated barrier)", inst->message);
    }
    v[VR_tau1] = tau[0];
    v[VR_tau2] = tau[1];
    write_diagnostics(inst);
    return NULL;
}

/* ComputationDelay.advance: the inputs at t predicted to t + h, the law there (the torque output
   from t + h on), its adaptation over the step */
static const char *delayed_step(Instance *inst, double h) {
    ModelState *m = &inst->m;
    double th[2], dth[2], thd[2], dthd[2], ddthd[2], tau[2] = {0.0, 0.0};
    const char *problem;
    int result;
    law_inputs(inst, th, dth, thd, dthd, ddthd);
    predict(m, h, th, dth, thd, dthd, ddthd);
    set_sample_period(m, h);
    inst->message[0] = '\0';
    result = law_compute(inst, th, dth, thd, dthd, ddthd, tau);
    if (result < 0) return inst->message;
    if (result == 1) {
        /* The controller stops driving the arm: torque outputs NaN, and this step fails. */
        m->applied[0] = m->applied[1] = NAN;
        model_outputs(inst);
        append(m->step_problem, sizeof m->step_problem, " (barrier_guard = 0: stopping, torque outputs NaN "
               "from the refused step on)");
        return m->step_problem;
    }
    if (m->barrier_status && !m->warned) {
        m->warned = 1;
        log_msg(inst, SLAVE_WARNING, "%s (barrier_guard = 1: continuing with a saturated barrier)", inst->message);
    }
    problem = law_advance(inst, h);
    if (problem) return problem;
    m->applied[0] = tau[0];
    m->applied[1] = tau[1];
    return model_outputs(inst);
}

static const char *model_step(Instance *inst, double t, double h) {
    (void)t;
    if (inst->m.step_problem[0]) {
        inst->values[VR_tau1] = inst->values[VR_tau2] = NAN;   /* the stop, refused: NaN torque */
        return inst->m.step_problem;
    }
    if (inst->m.delayed) return delayed_step(inst, h);
    return law_advance(inst, h);
}
