/*
 * dw_controller.c -- the sampled controller of dw_controller.h.
 *
 * A line-by-line port of the compiled Python it was exported from, so the
 * two compute the same numbers: the gait evaluation of
 * discwalker/gait/_kernels.py (Bezier shape and speed with their landing-rule
 * extensions, piecewise-Chebyshev references by Clenshaw sums, reading the
 * same packed block dw_gait[]), the laws of discwalker/control/_kernels.py
 * (paper_law, hzd_law, time_law and the last-row solve), the estimator of
 * discwalker/control/_sensors.py and the step bookkeeping (disc-speed
 * regulation) of the closed loop's reset.  The dynamics dw_dynamics() and
 * the swing foot dw_swing_foot() are printed by sympy (dw_dynamics.c).
 * State layout q = (q_d, q_r..., q_N) as everywhere in discwalker.
 */
#include "dw_controller.h"

#include "dw_dynamics.h"
#include "dw_tables.h"

#define DW_PIVOT_TOL DW_C(1e-12)

/* ---- the gait (discwalker/gait/_kernels.py) ---------------------------- */

/* sum_k Delta^order c_k B_{k, deg-order}(s); the binomials C(n, k) from
 * dw_binomial (the Python side's running products binom (n - k) / (k + 1),
 * exact integers: the same numbers without a division a term) */
static dw_real bernstein_diff_sum(const dw_real *c, int deg, int order, dw_real s)
{
    const int n = deg - order;
    dw_real one = DW_C(1.0) - s, acc = DW_C(0.0), sk = DW_C(1.0);
    dw_real op[DW_DEG_MAX + 1];
    int k;
    if (n < 0)
        return DW_C(0.0);
    op[0] = DW_C(1.0);
    for (k = 1; k <= n; k++)
        op[k] = op[k - 1] * one;
    for (k = 0; k <= n; k++) {
        dw_real ck;
        if (order == 0)
            ck = c[k];
        else if (order == 1)
            ck = c[k + 1] - c[k];
        else
            ck = c[k + 2] - DW_C(2.0) * c[k + 1] + c[k];
        acc += ck * dw_binomial[n][k] * sk * op[n - k];
        sk *= s;
    }
    return acc;
}

/* Bezier polynomial with control points c[0..deg] at s: B, dB/ds, d2B/ds2 */
static void bezier(const dw_real *c, int deg, dw_real s, dw_real *v, dw_real *d1, dw_real *d2)
{
    *v = bernstein_diff_sum(c, deg, 0, s);
    *d1 = (dw_real)deg * bernstein_diff_sum(c, deg, 1, s);
    *d2 = (dw_real)(deg * (deg - 1)) * bernstein_diff_sum(c, deg, 2, s);
}

#define GAIT(slot) (dw_gait[DW_G_##slot])

/* h_r_ref(q_N) and its first two q_N-derivatives */
static void shape_eval(dw_real qN, dw_real h[DW_NR], dw_real dh[DW_NR], dw_real ddh[DW_NR])
{
    const dw_real qp = GAIT(Q_PLUS), qm = GAIT(Q_MINUS), mg = GAIT(TANGENT_MARGIN);
    const int deg = (int)GAIT(DEG_H);
    const dw_real *c = dw_gait + (int)GAIT(SHAPE_AT);
    const dw_real w = qm - qp;
    const dw_real s = (qN - qp) / w;
    dw_real se = s, ds;
    const int hold = (int)GAIT(HOLD_ROWS);
    const int la = (int)GAIT(LANDING_AT);
    int i;
    if (s < -mg)
        se = -mg;
    else if (s > DW_C(1.0) + mg)
        se = DW_C(1.0) + mg;
    ds = (s - se) * w;
    for (i = 0; i < DW_NR; i++) {
        dw_real v, d1, d2;
        bezier(c + i * (deg + 1), deg, se, &v, &d1, &d2);
        d1 /= w;
        d2 /= w * w;
        if (ds == DW_C(0.0)) {
            h[i] = v;
            dh[i] = d1;
            ddh[i] = d2;
        } else if (ds > DW_C(0.0) && ((hold >> i) & 1)) { /* held past the end ("hold-knee") */
            const dw_real L = GAIT(HOLD_SETTLE) * w, e = DW_EXP(-ds / L);
            h[i] = v + d1 * L * (DW_C(1.0) - e);
            dh[i] = d1 * e;
            ddh[i] = -d1 * e / L;
        } else if (la >= 0 && dw_gait[la + 4 * i + (ds > DW_C(0.0) ? 1 : 3)] > DW_C(0.0)) {
            /* settling outside the step ("hold-pose"): the slope from d1 to a */
            const int j = la + 4 * i + (ds > DW_C(0.0) ? 0 : 2);
            const dw_real a = dw_gait[j], L = dw_gait[j + 1] * w;
            const dw_real sg = ds > DW_C(0.0) ? DW_C(1.0) : DW_C(-1.0);
            const dw_real e = DW_EXP(-sg * ds / L);
            h[i] = v + a * ds + sg * (d1 - a) * L * (DW_C(1.0) - e);
            dh[i] = a + (d1 - a) * e;
            ddh[i] = -sg * (d1 - a) * e / L;
        } else { /* the tangent extension (landing rule) */
            h[i] = v + d1 * ds;
            dh[i] = d1;
            ddh[i] = DW_C(0.0);
        }
    }
}

#if DW_LAW == DW_LAW_PAPER
/* V(q_N), V'(q_N): Bezier over the tangent margin, then the settling extension */
static void speed_at(dw_real qN, dw_real *V, dw_real *dV)
{
    const dw_real qp = GAIT(Q_PLUS), qm = GAIT(Q_MINUS), mg = GAIT(TANGENT_MARGIN);
    const int deg = (int)GAIT(DEG_V);
    const dw_real *c = dw_gait + (int)GAIT(SPEED_AT);
    const dw_real w = qm - qp;
    const dw_real s = (qN - qp) / w;
    dw_real v, d1, d2;
    if (s < -mg || s > DW_C(1.0) + mg) {
        const dw_real se = s < -mg ? -mg : DW_C(1.0) + mg;
        dw_real L, d, e, sg;
        bezier(c, deg, se, &v, &d1, &d2);
        d1 /= w;
        L = GAIT(SPEED_SETTLE) * w;
        if (DW_FABS(d1) * L > DW_C(0.5) * v) /* keeps V >= V_e / 2 > 0 */
            L = DW_C(0.5) * v / DW_FABS(d1);
        d = qN - (qp + se * w);
        if (L <= DW_C(0.0)) {
            *V = v;
            *dV = DW_C(0.0);
            return;
        }
        e = DW_EXP(-DW_FABS(d) / L);
        sg = d > DW_C(0.0) ? DW_C(1.0) : DW_C(-1.0);
        *V = v + sg * d1 * L * (DW_C(1.0) - e);
        *dV = d1 * e;
        return;
    }
    bezier(c, deg, s, &v, &d1, &d2);
    *V = v;
    *dV = d1 / w;
}
#endif

#if DW_LAW != DW_LAW_HZD || DW_RS == 1 /* HZD without a disc reads no Chebyshev reference */
/* the Clenshaw sums of the three series c[0..m), c[m..2m), c[2m..3m) at u */
static void clenshaw3(const dw_real *c, int m, dw_real u, dw_real f[3])
{
    dw_real b1 = DW_C(0.0), b2 = DW_C(0.0), e1 = DW_C(0.0), e2 = DW_C(0.0);
    dw_real g1 = DW_C(0.0), g2 = DW_C(0.0);
    const dw_real u2 = DW_C(2.0) * u;
    int k;
    for (k = m - 1; k > 0; k--) {
        const dw_real b0 = c[k] + u2 * b1 - b2;
        const dw_real e0 = c[m + k] + u2 * e1 - e2;
        const dw_real g0 = c[2 * m + k] + u2 * g1 - g2;
        b2 = b1;
        b1 = b0;
        e2 = e1;
        e1 = e0;
        g2 = g1;
        g1 = g0;
    }
    f[0] = c[0] + u * b1 - b2;
    f[1] = c[m] + u * e1 - e2;
    f[2] = c[2 * m] + u * g1 - g2;
}

/* a piecewise-Chebyshev function (block at dw_gait + o) at x: f, f', f'' */
static void chebpw_eval(int o, dw_real x, dw_real f[3])
{
    const dw_real *blk = dw_gait + o;
    const int npieces = (int)blk[DW_CH_N_PIECES];
    const dw_real *p = blk + DW_CH_FIRST_PIECE, *first = p, *last = p;
    dw_real d;
    int k;
    for (k = 0; k < npieces; k++) {
        const dw_real a = p[DW_PC_A], b = p[DW_PC_B];
        const int m = (int)p[DW_PC_M];
        last = p;
        if (a <= x && x <= b) {
            clenshaw3(p + DW_PC_COEF, m, (DW_C(2.0) * x - a - b) / (b - a), f);
            return;
        }
        p = p + DW_PC_COEF + 3 * m;
    }
    /* outside: the second-order Taylor polynomial of the nearest end */
    if (x < first[DW_PC_A]) {
        clenshaw3(first + DW_PC_COEF, (int)first[DW_PC_M], DW_C(-1.0), f);
        d = x - first[DW_PC_A];
    } else {
        clenshaw3(last + DW_PC_COEF, (int)last[DW_PC_M], DW_C(1.0), f);
        d = x - last[DW_PC_B];
    }
    f[0] = f[0] + f[1] * d + DW_C(0.5) * f[2] * d * d;
    f[1] = f[1] + f[2] * d;
}
#endif

/* ---- the laws (discwalker/control/_kernels.py) ------------------------- */

/* u = (D ddq + H)[:n-1] (the actuated rows, B = [I; 0]) */
static void inputs(const dw_real D[DW_NQ * DW_NQ], const dw_real H[DW_NQ],
                   const dw_real ddq[DW_NQ], dw_real u[DW_NU])
{
    int i, j;
    for (i = 0; i < DW_NU; i++) {
        dw_real acc = H[i];
        for (j = 0; j < DW_NQ; j++)
            acc += D[i * DW_NQ + j] * ddq[j];
        u[i] = acc;
    }
}

#if DW_LAW != DW_LAW_HZD
/* solve the last row for ddq[free], then u */
static int finish(const dw_real D[DW_NQ * DW_NQ], const dw_real H[DW_NQ], dw_real ddq[DW_NQ],
                  dw_real u[DW_NU], int free)
{
    const int n = DW_NQ;
    const dw_real piv = D[(n - 1) * n + free];
    const dw_real scale = DW_FABS(D[(n - 1) * n + n - 1]);
    dw_real s = H[n - 1];
    int j;
    if (DW_FABS(piv) <= DW_PIVOT_TOL * scale)
        return DW_ERR_DECOUPLING;
    for (j = 0; j < n; j++)
        if (j != free)
            s += D[(n - 1) * n + j] * ddq[j];
    ddq[free] = -s / piv;
    inputs(D, H, ddq, u);
    return DW_OK;
}
#endif

#define KP(i, j) (dw_ctrl[DW_K_KP + (i) * DW_NR + (j)])
#define KV(i, j) (dw_ctrl[DW_K_KP + DW_NR * DW_NR + (i) * DW_NR + (j)])

#if DW_LAW == DW_LAW_PAPER
/* The paper's two-level controller, eqs. (Chap2_LinearInput),
 * (Chap2_ControlLaw_Vr), (ControlLaw_vn): h = (q_r - h_r_ref(q_N), q_N),
 * v_r = -Kp h_r - Kv dh_r, v_N = V' dq_N + gamma S' b - beta0 (dq_N - V)
 * + d/dt(gamma/beta0 S' b), b = sigma_N - S(q_N); y = (h_r, dh_r, b, c). */
static int law(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real D[DW_NQ * DW_NQ],
               const dw_real H[DW_NQ], dw_real GN, dw_real sigma_offset, double tau,
               dw_real ddq[DW_NQ], dw_real u[DW_NU], dw_real y[DW_NY], dw_real dh[DW_NR + 1])
{
    const int n = DW_NQ;
    const dw_real beta0 = dw_ctrl[DW_K_BETA0], gamma = dw_ctrl[DW_K_GAMMA];
    const dw_real qN = q[n - 1], dqN = dq[n - 1];
    dw_real href[DW_NR], dhref[DW_NR], ddhref[DW_NR], S[3];
    dw_real V, dV, sigma = DW_C(0.0), b, k2, db, r, vN, c;
    int i, j;
    (void)tau;
    shape_eval(qN, href, dhref, ddhref);
    for (i = 0; i < DW_NR; i++)
        dh[i] = dhref[i];
    dh[DW_NR] = DW_C(0.0);
    speed_at(qN, &V, &dV);
    chebpw_eval((int)GAIT(MOMENTUM_AT), qN, S);
    S[0] += sigma_offset;
    for (j = 0; j < n; j++)
        sigma += D[(n - 1) * n + j] * dq[j];
    b = sigma - S[0];
    k2 = -GN;
    db = k2 - S[1] * dqN;
    r = gamma / beta0;
    vN = dV * dqN + gamma * S[1] * b - beta0 * (dqN - V) + r * (S[2] * dqN * b + S[1] * db);
    c = dqN - V - r * S[1] * b;
    ddq[n - 1] = vN;
    for (i = 0; i < DW_NR; i++) {
        y[i] = q[DW_RS + i] - href[i];
        y[DW_NR + i] = dq[DW_RS + i] - dhref[i] * dqN;
    }
    for (i = 0; i < DW_NR; i++) {
        dw_real vr = DW_C(0.0);
        for (j = 0; j < DW_NR; j++)
            vr -= KP(i, j) * y[j] + KV(i, j) * y[DW_NR + j];
        ddq[DW_RS + i] = vr + dhref[i] * vN + ddhref[i] * dqN * dqN;
    }
    y[2 * DW_NR] = b;
    y[2 * DW_NR + 1] = c;
    return finish(D, H, ddq, u, 0);
}
#elif DW_LAW == DW_LAW_HZD
/* Classic hybrid-zero-dynamics control (Westervelt et al. 2007): outputs
 * (q_d - h_d(q_N), q_r - h_r_ref(q_N)) driven by PD to zero; q_N follows the
 * zero dynamics.  y = (e_r, de_r, e_d, de_d). */
static int law(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real D[DW_NQ * DW_NQ],
               const dw_real H[DW_NQ], dw_real GN, dw_real sigma_offset, double tau,
               dw_real ddq[DW_NQ], dw_real u[DW_NU], dw_real y[DW_NY], dw_real dh[DW_NR + 1])
{
    const int n = DW_NQ;
    const dw_real qN = q[n - 1], dqN = dq[n - 1];
    dw_real href[DW_NR], dhref[DW_NR], ddhref[DW_NR];
    dw_real ed, ded, num, den, ddqN;
#if DW_RS == 1
    dw_real a0, dhd;
#endif
    int i, j;
    (void)GN;
    (void)sigma_offset;
    (void)tau;
    shape_eval(qN, href, dhref, ddhref);
    for (i = 0; i < DW_NR; i++)
        dh[i] = dhref[i];
    dh[DW_NR] = DW_C(0.0);
#if DW_RS == 1 /* the disc output */
    {
        const dw_real kpd = dw_ctrl[DW_K_KP_D], kvd = dw_ctrl[DW_K_KV_D];
        dw_real hd[3];
        chebpw_eval((int)GAIT(DISC_REF_AT), qN, hd);
        dhd = hd[1];
        dh[DW_NR] = dhd;
        ed = q[0] - hd[0];
        ded = dq[0] - dhd * dqN;
        a0 = -kpd * ed - kvd * ded + hd[2] * dqN * dqN;
        num = H[n - 1] + D[(n - 1) * n + 0] * a0;
        den = D[(n - 1) * n + n - 1] + D[(n - 1) * n + 0] * dhd;
    }
#else /* no disc: the shape outputs only */
    ed = DW_C(0.0);
    ded = DW_C(0.0);
    num = H[n - 1];
    den = D[(n - 1) * n + n - 1];
#endif
    for (i = 0; i < DW_NR; i++) {
        y[i] = q[DW_RS + i] - href[i];
        y[DW_NR + i] = dq[DW_RS + i] - dhref[i] * dqN;
    }
    for (i = 0; i < DW_NR; i++) {
        dw_real a = ddhref[i] * dqN * dqN;
        for (j = 0; j < DW_NR; j++)
            a -= KP(i, j) * y[j] + KV(i, j) * y[DW_NR + j];
        ddq[DW_RS + i] = a; /* provisional: the constant part */
        num += D[(n - 1) * n + DW_RS + i] * a;
        den += D[(n - 1) * n + DW_RS + i] * dhref[i];
    }
    if (DW_FABS(den) <= DW_PIVOT_TOL * DW_FABS(D[(n - 1) * n + n - 1]))
        return DW_ERR_ZERO_DYNAMICS;
    ddqN = -num / den;
    ddq[n - 1] = ddqN;
#if DW_RS == 1
    ddq[0] = a0 + dhd * ddqN;
#endif
    for (i = 0; i < DW_NR; i++)
        ddq[DW_RS + i] += dhref[i] * ddqN;
    y[2 * DW_NR] = ed;
    y[2 * DW_NR + 1] = ded;
    inputs(D, H, ddq, u);
    return DW_OK;
}
#elif DW_LAW == DW_LAW_TIME
/* Time-indexed computed torque on q_r(t), q_N(t) of the nominal step, clock
 * reset at each touchdown (tau = t - t_start).  y = (e_r, de_r, e_N, de_N). */
static int law(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real D[DW_NQ * DW_NQ],
               const dw_real H[DW_NQ], dw_real GN, dw_real sigma_offset, double tau,
               dw_real ddq[DW_NQ], dw_real u[DW_NU], dw_real y[DW_NY], dw_real dh[DW_NR + 1])
{
    const int n = DW_NQ;
    const dw_real kpN = dw_ctrl[DW_K_KP_N], kvN = dw_ctrl[DW_K_KV_N];
    dw_real ref[3], href[DW_NR], dhref[DW_NR], ddhref[DW_NR], qs, dqs, ddqs, eN, deN;
    int i, j;
    (void)GN;
    (void)sigma_offset;
    chebpw_eval((int)GAIT(TIME_REF_AT), (dw_real)tau, ref);
    qs = ref[0];
    dqs = ref[1];
    ddqs = ref[2];
    shape_eval(qs, href, dhref, ddhref);
    for (i = 0; i < DW_NR; i++)
        dh[i] = dhref[i];
    dh[DW_NR] = DW_C(0.0);
    eN = q[n - 1] - qs;
    deN = dq[n - 1] - dqs;
    ddq[n - 1] = ddqs - kpN * eN - kvN * deN;
    for (i = 0; i < DW_NR; i++) {
        y[i] = q[DW_RS + i] - href[i];
        y[DW_NR + i] = dq[DW_RS + i] - dhref[i] * dqs;
    }
    for (i = 0; i < DW_NR; i++) {
        dw_real a = ddhref[i] * dqs * dqs + dhref[i] * ddqs;
        for (j = 0; j < DW_NR; j++)
            a -= KP(i, j) * y[j] + KV(i, j) * y[DW_NR + j];
        ddq[DW_RS + i] = a;
    }
    y[2 * DW_NR] = eN;
    y[2 * DW_NR + 1] = deN;
    if (DW_RS == 0)
        return DW_ERR_DECOUPLING; /* no disc: nothing left to solve the last row with */
    return finish(D, H, ddq, u, 0);
}
#else
#error "DW_LAW must be DW_LAW_PAPER, DW_LAW_HZD or DW_LAW_TIME"
#endif

/* clip u to the torque limits; returns 1 if any component was clipped */
static int saturate(dw_real u[DW_NU])
{
    int i, clipped = 0;
    for (i = 0; i < DW_NU; i++) {
        const dw_real lim = dw_torque_limit[i];
        if (u[i] > lim) {
            u[i] = lim;
            clipped = 1;
        } else if (u[i] < -lim) {
            u[i] = -lim;
            clipped = 1;
        }
    }
    return clipped;
}

#if DW_CONSTRAINED
#include "dw_envelope.h"
#endif

#if DW_CONSTRAINED
int dw_envelope_apply(const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                      const dw_real D[DW_NQ * DW_NQ], uint32_t steps, const dw_real dh[DW_NR + 1],
                      dw_real ddq[DW_NQ], dw_real u[DW_NU])
{
    return within_envelope(q, dq, D, steps, dh, ddq, u);
}
#endif

static int law_saturated(const dw_state *s, double t, const dw_real q[DW_NQ],
                         const dw_real dq[DW_NQ], dw_real u[DW_NU], dw_real y[DW_NY], int *sat,
                         int *limited)
{
    dw_real D[DW_NQ * DW_NQ], H[DW_NQ], GN, ddq[DW_NQ], dh[DW_NR + 1];
    int code;
    dw_dynamics(q, dq, dw_params, D, H, &GN);
#if DW_CONSTRAINED /* the motors' reflected rotor inertias on the actuated diagonal */
    {
        int i;
        for (i = 0; i < DW_NU; i++)
            D[i * DW_NQ + i] += dw_armature[i];
    }
#endif
    code = law(q, dq, D, H, GN, s->sigma_offset, t - s->t_start, ddq, u, y, dh);
    *limited = 0;
#if DW_CONSTRAINED
    if (code == DW_OK)
        *limited = within_envelope(q, dq, D, s->steps, dh, ddq, u);
#endif
    *sat = DW_SATURATE ? saturate(u) : 0;
    return code;
}

int dw_law(const dw_state *s, double t, const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
           dw_real u[DW_NU], dw_real y[DW_NY])
{
    int sat, limited;
    return law_saturated(s, t, q, dq, u, y, &sat, &limited);
}

/* ---- the sampled controller ------------------------------------------- */

/* x = Delta_q x (the other leg's labels) when leg B stands, else a copy */
static void to_labels(int label, const dw_real joints[DW_NQ], dw_real x[DW_NQ])
{
    int i, j;
    for (i = 0; i < DW_NQ; i++) {
        if (label) {
            dw_real a = DW_C(0.0);
            for (j = 0; j < DW_NQ; j++)
                a += dw_relabel[i * DW_NQ + j] * joints[j];
            x[i] = a;
        } else {
            x[i] = joints[i];
        }
    }
}

static dw_real disc_angle(const dw_real q[DW_NQ])
{
    dw_real a = DW_C(0.0);
    int i;
    for (i = 0; i < DW_NQ; i++)
        a += dw_disc_row[i] * q[i];
    return a;
}

#if !DW_EKF
/* the swing foot's distance ahead of the stance foot along the ground [m] */
static dw_real swing_ahead(const dw_real q[DW_NQ])
{
    dw_real r[2];
    dw_swing_foot(q, dw_params, r);
    return r[0] * DW_COS_SLOPE - r[1] * DW_SIN_SLOPE;
}
#endif

/* the end of a step at a touchdown seen at t (the closed loop's reset
 * bookkeeping): mean disc speed of the step, disc-speed regulation of the
 * momentum offset, the new step clock and disc reference */
static void touchdown(dw_state *s, double t, const dw_real q[DW_NQ])
{
    const double duration = t - s->t_start;
    dw_real mean_disc = DW_C(0.0);
    if (DW_HAS_DISC && duration > 0.0)
        mean_disc = (disc_angle(q) - s->disc_start) / (dw_real)duration;
#if DW_LAW == DW_LAW_PAPER && DW_HAS_DISC
    if (dw_ctrl[DW_K_REG_ON] != DW_C(0.0))
        s->sigma_offset -= dw_ctrl[DW_K_REG_GAIN] * dw_params[DW_P_DISC_INERTIA] *
                           (mean_disc - dw_ctrl[DW_K_REG_TARGET]);
#endif
    s->t_start = t;
    s->disc_start = disc_angle(q); /* absolute: the same in both labels */
    s->steps += 1;
    s->last_mean_disc = mean_disc;
}

void dw_init(dw_state *s, int stance, const dw_real dq0[DW_NQ])
{
    int i;
    s->started = 0;
    s->label = stance ? 1 : 0;
    s->t_prev = 0.0;
    s->t_start = 0.0;
    s->disc_start = DW_C(0.0);
    s->sigma_offset = DW_SIGMA_OFFSET0;
    s->last_mean_disc = DW_C(0.0);
    for (i = 0; i < DW_NQ; i++) {
        s->est.q_prev[i] = DW_C(0.0);
        s->est.dq_hat[i] = DW_C(0.0);
        s->dq0[i] = dq0 ? dq0[i] : DW_C(0.0);
    }
    for (i = 0; i < DW_NU; i++)
        s->torque[i] = DW_C(0.0);
    for (i = 0; i < DW_NY; i++)
        s->y[i] = DW_C(0.0);
#if DW_EKF
    for (i = 0; i < DW_NQ; i++)
        s->q0[i] = DW_C(0.0);
    s->has_q0 = 0;
    s->ekf.label = s->label;
#endif
    s->code = DW_OK;
    s->saturated = 0;
    s->limited = 0;
    s->steps = 0;
    s->samples = 0;
    s->missed = 0;
    s->failures = 0;
}

static int hold(dw_state *s, int code, dw_real torque[DW_NU])
{
    int i;
    for (i = 0; i < DW_NU; i++)
        torque[i] = s->torque[i];
    s->code = code;
    s->failures += 1;
    return code;
}

/* the law on (q, dq) in the current labels, then the torques to the joints' motors */
static int law_to_motors(dw_state *s, double t, const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                         dw_real torque[DW_NU])
{
    dw_real u[DW_NU];
    int i, j, code;
    code = law_saturated(s, t, q, dq, u, s->y, &s->saturated, &s->limited);
    if (code != DW_OK)
        return hold(s, code, torque);
    /* to the joints' motors: tau = (Delta_q^T (u, 0))[:n-1] while leg B stands */
    for (j = 0; j < DW_NU; j++) {
        if (s->label) {
            dw_real a = DW_C(0.0);
            for (i = 0; i < DW_NU; i++)
                a += dw_relabel[i * DW_NQ + j] * u[i];
            torque[j] = a;
        } else {
            torque[j] = u[j];
        }
        s->torque[j] = torque[j];
    }
    s->code = DW_OK;
    return DW_OK;
}

/* the number of periods since the last sample (k - 1 missed; counted) */
static int periods_since(dw_state *s, double t)
{
    const dw_real periods = (dw_real)(t - s->t_prev) / DW_PERIOD;
    const int k = periods > DW_C(1.5) ? (int)(periods + DW_C(0.5)) : 1;
    s->missed += (uint32_t)(k - 1);
    return k;
}

#if DW_EKF
void dw_start_state(dw_state *s, const dw_real q0[DW_NQ])
{
    int i;
    for (i = 0; i < DW_NQ; i++)
        s->q0[i] = q0[i];
    s->has_q0 = 1;
}

int dw_step_readings(dw_state *s, double t, const dw_readings *r, dw_real torque[DW_NU])
{
    dw_ekf *e = &s->ekf;
    int i, j;
    s->samples += 1;
    for (i = 0; i < DW_NJ; i++)
        if (!isfinite(r->enc[i]))
            return hold(s, DW_ERR_INPUT, torque);
    if ((dw_ekf_cfg[DW_EK_USE_GYRO] != DW_C(0.0) && !isfinite(r->gyro)) ||
        (dw_ekf_cfg[DW_EK_USE_ACC] != DW_C(0.0) && !(isfinite(r->acc[0]) && isfinite(r->acc[1]))) ||
        (dw_ekf_cfg[DW_EK_USE_TILT] != DW_C(0.0) && !isfinite(r->tilt)))
        return hold(s, DW_ERR_INPUT, torque);
    if (!isfinite(t) || (s->started && !(t > s->t_prev)))
        return hold(s, DW_ERR_TIME, torque);
    if (!s->started) { /* the EKF starts on the known start state (joint order) */
        dw_real x[DW_NX];
        for (i = 0; i < DW_NQ; i++) {
            x[i] = s->has_q0 ? s->q0[i] : (i < DW_NJ ? r->enc[i] : r->tilt);
            x[DW_NQ + i] = s->dq0[i];
        }
        dw_ekf_start(e, x);
        if (s->label) { /* leg B stands: the estimate in its labels */
            to_labels(1, x, e->xhat);
            to_labels(1, x + DW_NQ, e->xhat + DW_NQ);
            e->label = 1;
        }
        s->t_start = t;
        s->disc_start = disc_angle(e->xhat);
        s->started = 1;
    } else {
        /* the torques held over the last period, in the estimator's labels */
        dw_real ua[DW_NU];
        const uint32_t swing_bit = e->label ? 1u : 2u;
        const int k = periods_since(s, t);
        for (i = 0; i < DW_NU; i++) {
            if (e->label == 0) {
                ua[i] = s->torque[i];
            } else {
                dw_real a = DW_C(0.0);
                for (j = 0; j < DW_NU; j++)
                    a += dw_urel[i * DW_NU + j] * s->torque[j];
                ua[i] = a;
            }
        }
        for (i = 1; i < k; i++) /* lost samples: the prediction alone */
            dw_ekf_predict(e, ua);
        /* the EKF's own touchdown detection (the swing foot's switch, the foot
         * ahead in its estimate) and its reset; without switches the caller's
         * contact bit of the swing foot is the touchdown signal */
        if (dw_ekf_update(e, r, ua, (r->contact & swing_bit) != 0))
            touchdown(s, t, e->xhat);
        s->label = e->label;
    }
    s->t_prev = t;
    return law_to_motors(s, t, e->xhat, e->xhat + DW_NQ, torque);
}
#else
int dw_step_angles(dw_state *s, double t, const dw_real angles[DW_NQ], uint32_t contact,
                   dw_real torque[DW_NU])
{
    dw_real q[DW_NQ], dq[DW_NQ];
    int i;
    s->samples += 1;
    for (i = 0; i < DW_NQ; i++)
        if (!isfinite(angles[i]))
            return hold(s, DW_ERR_INPUT, torque);
    if (!isfinite(t) || (s->started && !(t > s->t_prev)))
        return hold(s, DW_ERR_TIME, torque);
    to_labels(s->label, angles, q);
    if (!s->started) { /* the estimator starts on dw_init's rates */
        dw_estimator_start(&s->est, angles, s->dq0);
        s->t_start = t;
        s->disc_start = disc_angle(q);
        s->started = 1;
    } else {
        /* 1. the leg switch: the swing foot's switch closed, the foot ahead */
        const uint32_t swing_bit = s->label ? 1u : 2u;
        /* 2. the estimator; k periods since the last sample (k - 1 missed) */
        const int k = periods_since(s, t);
        if ((contact & swing_bit) && swing_ahead(q) > DW_MIN_AHEAD) {
            touchdown(s, t, q);
            s->label = 1 - s->label;
            to_labels(s->label, angles, q);
        }
        dw_estimator_update(&s->est, angles, k);
    }
    s->t_prev = t;
    to_labels(s->label, s->est.dq_hat, dq);
    /* 3. the law in the current labels, 4. to the joints' motors */
    return law_to_motors(s, t, q, dq, torque);
}
#endif

void dw_angles_of_counts(const int32_t counts[DW_NJ], dw_real angles[DW_NJ])
{
    int i;
    for (i = 0; i < DW_NJ; i++)
        angles[i] = DW_C(6.283185307179586) * (dw_real)(counts[i] - dw_counts_zero[i]) /
                    (dw_real)dw_counts_per_rev[i];
}

int dw_step(dw_state *s, const dw_sensors *in, dw_real torque[DW_NU])
{
#if DW_EKF
    dw_readings r;
    dw_angles_of_counts(in->counts, r.enc);
    r.gyro = in->gyro;
    r.acc[0] = in->acc[0];
    r.acc[1] = in->acc[1];
    r.tilt = in->imu_pitch;
    r.contact = in->contact;
    return dw_step_readings(s, in->t, &r, torque);
#else
    dw_real angles[DW_NQ];
    dw_angles_of_counts(in->counts, angles);
    angles[DW_NQ - 1] = in->imu_pitch;
    return dw_step_angles(s, in->t, angles, in->contact, torque);
#endif
}
