/*
 * dw_envelope.h -- the constrained law (included once, by dw_controller.c,
 * when DW_CONSTRAINED): the law's commanded output accelerations realized
 * within the motors' torque-speed lines at the current joint speeds, the
 * torque limits, the disc-speed range, q_N's advance and the friction cone
 * with its least normal force (DW_EN_* of dw_envelope[]).
 *
 * A line-by-line port of the compiled Python it was exported from, so the
 * two compute the same numbers: within_envelope() of
 * discwalker/closedloop/_glue.py (how the rows are built), law_map() of
 * discwalker/control/_kernels.py (the affine map v -> ddq of each law) and
 * the dual active-set program solve_qp() of discwalker/control/_qp.py
 * (Goldfarb and Idnani 1983).  Where nothing binds the law's own torques
 * pass through untouched (bit for bit the plain law); otherwise
 * v = v_law + delta with the delta closest to 0, the shape outputs h_r first
 * (weight 1), then v_N (weight DW_EN_EPS), then v_N alone moved back
 * towards the law's within what the limits leave (docs/motors.md).
 *
 * No heap: every array is sized by DW_NU and DW_NCON (= 4 DW_NU + 6 rows).
 */
#ifndef DW_ENVELOPE_H
#define DW_ENVELOPE_H

/* The weighted program runs in double in either build: its priority weight
 * (DW_EN_EPS, 1e-6) makes its small systems as ill-conditioned as float's
 * precision (an active set of nearly parallel rows), so a float program takes
 * rounding for dependence and fails.  The float build converts the law's
 * numbers to double on entry and its torques back on return (on a Cortex-M4F
 * the double arithmetic is newlib's software floating point: docs/export.md
 * counts it) -- but for two unknowns (DW_NU == 2: one shape output and v_N,
 * compass_disc), where the float build solves the same program in float by
 * enumeration (DW_FLOAT_PROGRAM, solve_w2: the unconstrained minimizer, each
 * row's nearest point, each vertex; the feasible one of least objective),
 * whose formulas stay well conditioned whatever the weight. */
#if defined(DW_FLOAT) && DW_NU == 2
#define DW_FLOAT_PROGRAM 1
typedef float dw_qreal;
#define DW_Q(x) ((float)(x))
#define DW_QSQRT sqrtf
#define DW_QFABS fabsf
#define DW_QINF INFINITY
/* a row met within this relative to 1 + |x| (float's rounding of the rows) */
#define DW_W2_SLACK DW_Q(1e-5)
#else
#define DW_FLOAT_PROGRAM 0
typedef double dw_qreal;
#define DW_Q(x) ((double)(x))
#define DW_QSQRT sqrt
#define DW_QFABS fabs
#define DW_QINF ((double)INFINITY)
#endif
#define DW_EN(slot) DW_Q(dw_envelope[DW_EN_##slot])

/* the bits of the limits that bound (discwalker.control.envelope.LIMIT_BITS) */
#define DW_BIT_MOTOR 1
#define DW_BIT_TORQUE 2
#define DW_BIT_NORMAL 4
#define DW_BIT_FRICTION 8
#define DW_BIT_DISC 16
#define DW_BIT_ADVANCE 32
#define DW_BIT_RELAXED 64
/* The program's tolerances, the Python side's: DW_QP_TOL [rad/s^2]: a row
 * counts as met within it (each is tightened by twice it); DW_QP_DEP: a
 * Cholesky pivot this small relative to its diagonal means dependent active
 * rows; DW_QP_STEP: a primal step this small relative to the row's norm means
 * row q depends on the active rows; DW_QP_COL: a coefficient of v_N this
 * small is none (the second stage); DW_QP_BOUND: a row within this of its
 * bound counts as binding (the bits returned). */
#define DW_QP_TOL DW_Q(1e-9)
#define DW_QP_DEP DW_Q(1e-14)
#define DW_QP_STEP DW_Q(1e-13)
#define DW_QP_COL DW_Q(1e-12)
#define DW_QP_BOUND DW_Q(1e-6)
#define DW_QP_MAX_ITER 200
#define DW_QP_OK 0
#define DW_QP_INFEASIBLE 1
#define DW_QP_MAXITER 2

/* ---- the program (discwalker/control/_qp.py) --------------------------- */
#if DW_FLOAT_PROGRAM
/* 1 when x meets every row within the slack (relative to 1 + |x|) */
static int w2_feasible(const dw_qreal A[DW_NCON][DW_NU], const dw_qreal b[DW_NCON], int m,
                       dw_qreal x0, dw_qreal x1)
{
    const dw_qreal tol = DW_W2_SLACK * (DW_Q(1.0) + DW_QFABS(x0) + DW_QFABS(x1));
    int k;
    for (k = 0; k < m; k++)
        if (A[k][0] * x0 + A[k][1] * x1 - b[k] > tol)
            return 0;
    return 1;
}

/* The program of two unknowns, minimize 1/2 (p0 x0^2 + p1 x1^2) subject to
 * A[k] . x <= b[k], solved exactly by enumeration: its minimizer is the
 * unconstrained one (0), the projection of 0 onto one row's line (in the
 * metric p), or two rows' intersection; the feasible candidate of least
 * objective is it.  Each candidate is a closed formula of numbers of unit
 * size (the rows have unit norm) whatever the weight p1 / p0: well
 * conditioned in float, where the active-set steps are not. */
static int solve_w2(const dw_qreal p[DW_NU], const dw_qreal A[DW_NCON][DW_NU],
                    const dw_qreal b[DW_NCON], int m, dw_qreal x[DW_NU])
{
    dw_qreal best = DW_QINF;
    int i, j;
    x[0] = x[1] = DW_Q(0.0);
    if (w2_feasible(A, b, m, DW_Q(0.0), DW_Q(0.0)))
        return DW_QP_OK;
    for (i = 0; i < m; i++) {
        /* the row's line a . x = b_i nearest to 0 in the metric p */
        const dw_qreal g0 = A[i][0] / p[0], g1 = A[i][1] / p[1];
        const dw_qreal s = b[i] / (A[i][0] * g0 + A[i][1] * g1);
        const dw_qreal y0 = s * g0, y1 = s * g1;
        const dw_qreal f = p[0] * y0 * y0 + p[1] * y1 * y1;
        if (f < best && w2_feasible(A, b, m, y0, y1)) {
            best = f;
            x[0] = y0;
            x[1] = y1;
        }
        for (j = i + 1; j < m; j++) { /* the vertex of rows i and j */
            const dw_qreal det = A[i][0] * A[j][1] - A[i][1] * A[j][0];
            dw_qreal z0, z1, fz;
            if (DW_QFABS(det) <= DW_QP_COL)
                continue;
            z0 = (b[i] * A[j][1] - b[j] * A[i][1]) / det;
            z1 = (A[i][0] * b[j] - A[j][0] * b[i]) / det;
            fz = p[0] * z0 * z0 + p[1] * z1 * z1;
            if (fz < best && w2_feasible(A, b, m, z0, z1)) {
                best = fz;
                x[0] = z0;
                x[1] = z1;
            }
        }
    }
    return best < DW_QINF ? DW_QP_OK : DW_QP_INFEASIBLE;
}
#define DW_SOLVE(p, A, b, m, x) solve_w2(p, A, b, m, x)
#else
#define DW_SOLVE(p, A, b, m, x) solve_qp(p, A, b, m, x)

/* r = M^-1 g for the leading na x na block of M (overwritten by its
 * Cholesky factor); 0 when M is not positive definite to working precision */
static int qp_chol_solve(dw_qreal M[DW_NU][DW_NU], int na, const dw_qreal g[DW_NU],
                         dw_qreal r[DW_NU])
{
    int i, j, k;
    for (j = 0; j < na; j++) {
        dw_qreal s = M[j][j], d;
        for (k = 0; k < j; k++)
            s -= M[j][k] * M[j][k];
        if (s <= DW_QP_DEP * (DW_QFABS(M[j][j]) + DW_Q(1e-300)))
            return 0;
        d = DW_QSQRT(s);
        M[j][j] = d;
        for (i = j + 1; i < na; i++) {
            s = M[i][j];
            for (k = 0; k < j; k++)
                s -= M[i][k] * M[j][k];
            M[i][j] = s / d;
        }
    }
    for (i = 0; i < na; i++) {
        dw_qreal s = g[i];
        for (k = 0; k < i; k++)
            s -= M[i][k] * r[k];
        r[i] = s / M[i][i];
    }
    for (i = na - 1; i >= 0; i--) {
        dw_qreal s = r[i];
        for (k = i + 1; k < na; k++)
            s -= M[k][i] * r[k];
        r[i] = s / M[i][i];
    }
    return 1;
}

/* the primal step z and dual step r of adding row q to the active rows */
static int qp_directions(const dw_qreal p[DW_NU], const dw_qreal A[DW_NCON][DW_NU],
                         const int act[DW_NCON], int na, int q, dw_qreal r[DW_NU],
                         dw_qreal z[DW_NU])
{
    dw_qreal M[DW_NU][DW_NU], g[DW_NU];
    int i, j, k;
    for (i = 0; i < na; i++) {
        const int ai = act[i];
        dw_qreal s = DW_Q(0.0);
        for (k = 0; k < DW_NU; k++)
            s += A[ai][k] * A[q][k] / p[k];
        g[i] = s;
        for (j = 0; j <= i; j++) {
            const int aj = act[j];
            s = DW_Q(0.0);
            for (k = 0; k < DW_NU; k++)
                s += A[ai][k] * A[aj][k] / p[k];
            M[i][j] = s;
            M[j][i] = s;
        }
    }
    if (na > 0 && !qp_chol_solve(M, na, g, r))
        return 0;
    for (k = 0; k < DW_NU; k++) {
        dw_qreal s = A[q][k];
        for (i = 0; i < na; i++)
            s -= A[act[i]][k] * r[i];
        z[k] = -s / p[k];
    }
    return 1;
}

/* minimize 1/2 sum p_i x_i^2 subject to A[k] . x <= b[k] (k < m), from
 * x = 0; returns DW_QP_OK, DW_QP_INFEASIBLE or DW_QP_MAXITER */
static int solve_qp(const dw_qreal p[DW_NU], const dw_qreal A[DW_NCON][DW_NU],
                    const dw_qreal b[DW_NCON], int m, dw_qreal x[DW_NU])
{
    int act[DW_NCON], na = 0, it, i, j, k;
    dw_qreal lam[DW_NCON], r[DW_NU], z[DW_NU];
    for (k = 0; k < DW_NU; k++)
        x[k] = DW_Q(0.0); /* -c / p with c = 0 */
    for (it = 0; it < DW_QP_MAX_ITER; it++) {
        dw_qreal worst = DW_QP_TOL, lam_q = DW_Q(0.0);
        int q = -1;
        for (k = 0; k < m; k++) { /* the most violated row */
            dw_qreal s = -b[k];
            for (j = 0; j < DW_NU; j++)
                s += A[k][j] * x[j];
            if (s > worst) {
                worst = s;
                q = k;
            }
        }
        if (q < 0)
            return DW_QP_OK;
        for (;;) {
            dw_qreal t1 = DW_QINF, t2, t, zz = DW_Q(0.0), zn = DW_Q(0.0), s;
            int kdrop = -1;
            if (!qp_directions(p, A, act, na, q, r, z))
                return DW_QP_INFEASIBLE;
            for (i = 0; i < na; i++) /* the largest dual step keeping lam >= 0 */
                if (r[i] > DW_Q(0.0)) {
                    const dw_qreal ratio = lam[i] / r[i];
                    if (ratio < t1) {
                        t1 = ratio;
                        kdrop = i;
                    }
                }
            for (j = 0; j < DW_NU; j++) { /* the step that meets row q */
                zz -= z[j] * A[q][j];
                zn += A[q][j] * A[q][j] / p[j];
            }
            s = -b[q];
            for (j = 0; j < DW_NU; j++)
                s += A[q][j] * x[j];
            /* with DW_NU independent active rows row q is in their span (z = 0 in
             * exact arithmetic): a dual step only, never more rows than unknowns */
            t2 = zz > DW_QP_STEP * zn && na < DW_NU ? s / zz : DW_QINF;
            t = t1 < t2 ? t1 : t2;
            if (t == DW_QINF)
                return DW_QP_INFEASIBLE;
            if (t2 == DW_QINF) { /* row q depends on the active rows: a dual step */
                for (i = 0; i < na; i++)
                    lam[i] -= t * r[i];
                lam_q += t;
            } else {
                for (j = 0; j < DW_NU; j++)
                    x[j] += t * z[j];
                for (i = 0; i < na; i++)
                    lam[i] -= t * r[i];
                lam_q += t;
                if (t == t2) { /* row q is met: it joins the active rows */
                    act[na] = q;
                    lam[na] = lam_q;
                    na += 1;
                    break;
                }
            }
            /* drop the row whose multiplier reached zero, and try row q again */
            for (i = kdrop; i < na - 1; i++) {
                act[i] = act[i + 1];
                lam[i] = lam[i + 1];
            }
            na -= 1;
        }
    }
    return DW_QP_MAXITER;
}
#endif

/* ---- the rows (discwalker/closedloop/_glue.py) ------------------------- */

/* append the row a . delta <= rhs scaled to unit norm (none if a = 0) */
static int add_row(dw_qreal A[DW_NCON][DW_NU], dw_qreal b[DW_NCON], int bit[DW_NCON], int m,
                   const dw_qreal a[DW_NU], dw_qreal rhs, int tag)
{
    dw_qreal nrm = DW_Q(0.0);
    int k;
    for (k = 0; k < DW_NU; k++)
        nrm += a[k] * a[k];
    nrm = DW_QSQRT(nrm);
    if (nrm == DW_Q(0.0))
        return m;
    for (k = 0; k < DW_NU; k++)
        A[m][k] = a[k] / nrm;
    b[m] = rhs / nrm - DW_Q(2.0) * DW_QP_TOL;
    bit[m] = tag;
    return m + 1;
}

/* keep only the rows whose bit is in tags (in order); returns their count */
static int keep_rows(dw_qreal A[DW_NCON][DW_NU], dw_qreal b[DW_NCON], int bit[DW_NCON], int m,
                     int tags)
{
    int i, j, k = 0;
    for (i = 0; i < m; i++)
        if (bit[i] & tags) {
            for (j = 0; j < DW_NU; j++)
                A[k][j] = A[i][j];
            b[k] = b[i];
            bit[k] = bit[i];
            k++;
        }
    return k;
}

/* Lm: ddq(v) = ddq_law + Lm (v - v_law) of the exported law (control/_kernels.py
 * law_map); dh = h_r_ref'(q_N) and, for HZD with a disc, h_d'(q_N) last */
static void law_map(const dw_qreal D[DW_NQ * DW_NQ], const dw_qreal dh[DW_NR + 1],
                    dw_qreal Lm[DW_NQ][DW_NU])
{
    const int N = DW_NQ - 1;
    int i, k;
    (void)dh; /* the time law's map does not read it */
    for (i = 0; i < DW_NQ; i++)
        for (k = 0; k < DW_NU; k++)
            Lm[i][k] = DW_Q(0.0);
#if DW_LAW == DW_LAW_HZD || DW_RS == 0
    {
        const int hzd = DW_LAW == DW_LAW_HZD;
        dw_qreal dhd = DW_Q(0.0), den = D[N * DW_NQ + N];
        if (DW_RS == 1 && hzd) {
            dhd = dh[DW_NR];
            den += D[N * DW_NQ + 0] * dhd;
        }
        for (i = 0; i < DW_NR; i++)
            if (hzd)
                den += D[N * DW_NQ + DW_RS + i] * dh[i];
        for (k = 0; k < DW_NU; k++) {
            /* column k drives coordinate DW_RS + k (shape) or the disc (k == DW_NR) */
            const int j = k < DW_NR ? DW_RS + k : 0;
            const dw_qreal a = -D[N * DW_NQ + j] / den;
            Lm[N][k] = a;
            if (DW_RS == 1)
                Lm[0][k] = dhd * a;
            if (hzd)
                for (i = 0; i < DW_NR; i++)
                    Lm[DW_RS + i][k] = dh[i] * a;
            Lm[j][k] += DW_Q(1.0);
        }
    }
#else
    {
        const dw_qreal piv = D[N * DW_NQ + 0];
        dw_qreal s = D[N * DW_NQ + N];
        for (k = 0; k < DW_NR; k++) {
            Lm[DW_RS + k][k] = DW_Q(1.0);
            Lm[0][k] = -D[N * DW_NQ + DW_RS + k] / piv;
        }
        Lm[N][DW_NR] = DW_Q(1.0);
#if DW_LAW == DW_LAW_PAPER
        for (i = 0; i < DW_NR; i++) {
            Lm[DW_RS + i][DW_NR] = dh[i];
            s += D[N * DW_NQ + DW_RS + i] * dh[i];
        }
#endif
        Lm[0][DW_NR] = -s / piv;
    }
#endif
}

/* the stance foot's ground reaction (tangential, normal) [N] that the model
 * predicts for ddq: m (J_com ddq + dJ_com dq) + m g in the ground frame; the
 * centre of mass's Jacobian and velocity product go to CK */
static void model_reaction(const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                           const dw_qreal ddq[DW_NQ], dw_qreal CK[2 * (DW_NQ + 1)], dw_qreal *ft,
                           dw_qreal *fn)
{
    const dw_qreal mt = DW_Q(DW_TOTAL_MASS);
    dw_qreal ax, az, fx, fz;
    dw_real ck[2 * (DW_NQ + 1)];
    int j;
    dw_com_kinematics(q, dq, dw_params, ck);
    for (j = 0; j < 2 * (DW_NQ + 1); j++)
        CK[j] = DW_Q(ck[j]);
    ax = CK[DW_NQ];
    az = CK[DW_NQ + 1 + DW_NQ];
    for (j = 0; j < DW_NQ; j++) {
        ax += CK[j] * ddq[j];
        az += CK[DW_NQ + 1 + j] * ddq[j];
    }
    fx = mt * ax;
    fz = mt * (az + DW_Q(dw_params[DW_P_GRAVITY]));
    *ft = fx * DW_Q(DW_COS_SLOPE) - fz * DW_Q(DW_SIN_SLOPE);
    *fn = fx * DW_Q(DW_SIN_SLOPE) + fz * DW_Q(DW_COS_SLOPE);
}

/* The constrained law: the law's ddq, u on entry (D with the armature, dh of
 * the law); on return those of v = v_law + delta.  `steps`: touchdowns since
 * the start (the friction cone binds while fewer than DW_EN_FRICTION_STEPS).
 * Returns the bits of the limits that bound (0: the law's numbers, untouched). */
static int within_envelope(const dw_real q_[DW_NQ], const dw_real dq_[DW_NQ],
                           const dw_real D_[DW_NQ * DW_NQ], uint32_t steps,
                           const dw_real dh_[DW_NR + 1], dw_real ddq_[DW_NQ], dw_real u_[DW_NU])
{
    const int friction = (dw_qreal)steps < DW_EN(FRICTION_STEPS);
    const dw_qreal mu = DW_EN(MU), fmin = DW_EN(MIN_NORMAL), wmax = DW_EN(DISC_MAX);
    const dw_qreal rate = DW_EN(DISC_RATE), arate = DW_EN(ADVANCE_RATE);
    dw_qreal Lm[DW_NQ][DW_NU], Um[DW_NU][DW_NU], A[DW_NCON][DW_NU], bq[DW_NCON];
    dw_qreal row[DW_NU], x[DW_NU], p[DW_NU], CK[2 * (DW_NQ + 1)];
    dw_qreal ft = DW_Q(0.0), fn = DW_Q(0.0);
    int bit[DW_NCON], need = 0, m = 0, i, j, k, status, relaxed = 0, bits, it, keep;
    dw_qreal dq[DW_NQ], D[DW_NQ * DW_NQ], dh[DW_NR + 1], ddq[DW_NQ], u[DW_NU];
    for (i = 0; i < DW_NQ; i++) { /* in double (exact copies in the double build) */
        dq[i] = DW_Q(dq_[i]);
        ddq[i] = DW_Q(ddq_[i]);
    }
    for (i = 0; i < DW_NQ * DW_NQ; i++)
        D[i] = DW_Q(D_[i]);
    for (i = 0; i < DW_NR + 1; i++)
        dh[i] = DW_Q(dh_[i]);
    for (i = 0; i < DW_NU; i++)
        u[i] = DW_Q(u_[i]);
    /* ---- the law's own numbers first: nothing changes when they fit */
    for (i = 0; i < DW_NU; i++) {
        const dw_qreal stall = DW_Q(dw_envelope[DW_EN_STALL + i]);
        if (stall < DW_QINF) {
            const dw_qreal r = dq[i] / DW_Q(dw_envelope[DW_EN_NO_LOAD + i]);
            const dw_qreal hi = stall * (DW_Q(1.0) - r), lo = -stall * (DW_Q(1.0) + r);
            if (u[i] > (hi < stall ? hi : stall) || u[i] < (lo > -stall ? lo : -stall))
                need = 1;
        }
        if (DW_QFABS(u[i]) > DW_Q(dw_envelope[DW_EN_TORQUE + i]))
            need = 1;
    }
    if (DW_HAS_DISC && wmax < DW_QINF)
        if (ddq[0] > rate * (wmax - dq[0]) || ddq[0] < -rate * (wmax + dq[0]))
            need = 1;
    if (friction) {
        model_reaction(q_, dq_, ddq, CK, &ft, &fn);
        if (!(DW_QFABS(ft) <= mu * fn && fn >= fmin))
            need = 1;
    }
    if (!need)
        return 0;
    /* ---- the affine map v -> (ddq, u) and the program's rows in delta */
    law_map(D, dh, Lm);
    for (i = 0; i < DW_NU; i++)
        for (k = 0; k < DW_NU; k++) {
            dw_qreal s = DW_Q(0.0);
            for (j = 0; j < DW_NQ; j++)
                s += D[i * DW_NQ + j] * Lm[j][k];
            Um[i][k] = s;
        }
    for (i = 0; i < DW_NU; i++) {
        const dw_qreal stall = DW_Q(dw_envelope[DW_EN_STALL + i]);
        const dw_qreal tq = DW_Q(dw_envelope[DW_EN_TORQUE + i]);
        if (stall < DW_QINF) {
            const dw_qreal r = dq[i] / DW_Q(dw_envelope[DW_EN_NO_LOAD + i]);
            dw_qreal hi = stall * (DW_Q(1.0) - r), lo = -stall * (DW_Q(1.0) + r);
            hi = hi < stall ? hi : stall;
            lo = lo > -stall ? lo : -stall;
            m = add_row(A, bq, bit, m, Um[i], hi - u[i], DW_BIT_MOTOR);
            for (k = 0; k < DW_NU; k++)
                row[k] = -Um[i][k];
            m = add_row(A, bq, bit, m, row, u[i] - lo, DW_BIT_MOTOR);
        }
        if (tq < DW_QINF) {
            m = add_row(A, bq, bit, m, Um[i], tq - u[i], DW_BIT_TORQUE);
            for (k = 0; k < DW_NU; k++)
                row[k] = -Um[i][k];
            m = add_row(A, bq, bit, m, row, tq + u[i], DW_BIT_TORQUE);
        }
    }
    if (friction) {
        const dw_qreal mt = DW_Q(DW_TOTAL_MASS);
        dw_qreal gt[DW_NU], gn[DW_NU];
        for (k = 0; k < DW_NU; k++) {
            dw_qreal ax = DW_Q(0.0), az = DW_Q(0.0);
            for (j = 0; j < DW_NQ; j++) {
                ax += CK[j] * Lm[j][k];
                az += CK[DW_NQ + 1 + j] * Lm[j][k];
            }
            gt[k] = mt * (ax * DW_Q(DW_COS_SLOPE) - az * DW_Q(DW_SIN_SLOPE));
            gn[k] = mt * (ax * DW_Q(DW_SIN_SLOPE) + az * DW_Q(DW_COS_SLOPE));
        }
        for (k = 0; k < DW_NU; k++)
            row[k] = gt[k] - mu * gn[k];
        m = add_row(A, bq, bit, m, row, mu * fn - ft, DW_BIT_FRICTION);
        for (k = 0; k < DW_NU; k++)
            row[k] = -gt[k] - mu * gn[k];
        m = add_row(A, bq, bit, m, row, mu * fn + ft, DW_BIT_FRICTION);
        for (k = 0; k < DW_NU; k++)
            row[k] = -gn[k];
        m = add_row(A, bq, bit, m, row, fn - fmin, DW_BIT_NORMAL);
    }
    if (DW_HAS_DISC && wmax < DW_QINF) {
        m = add_row(A, bq, bit, m, Lm[0], rate * (wmax - dq[0]) - ddq[0], DW_BIT_DISC);
        for (k = 0; k < DW_NU; k++)
            row[k] = -Lm[0][k];
        m = add_row(A, bq, bit, m, row, ddq[0] + rate * (wmax + dq[0]), DW_BIT_DISC);
    }
    /* q_N's advance: a row of the program, never a reason to change the law */
    for (k = 0; k < DW_NU; k++)
        row[k] = -Lm[DW_NQ - 1][k];
    m = add_row(A, bq, bit, m, row, ddq[DW_NQ - 1] + arate * dq[DW_NQ - 1], DW_BIT_ADVANCE);
    /* ---- the program: the shape first (weight 1), the rest (weight eps) */
    for (k = 0; k < DW_NU; k++)
        p[k] = k < DW_NR ? DW_Q(1.0) : DW_EN(EPS);
    status = DW_SOLVE(p, (const dw_qreal(*)[DW_NU])A, bq, m, x);
    /* where the rows exclude each other they give way in order: q_N's
     * advance, then the ground's cone and the disc's range, then the normal force */
    keep = DW_BIT_MOTOR | DW_BIT_TORQUE | DW_BIT_NORMAL | DW_BIT_FRICTION | DW_BIT_DISC;
    for (it = 0; it < 3; it++) {
        if (status == DW_QP_OK)
            break;
        relaxed = DW_BIT_RELAXED;
        m = keep_rows(A, bq, bit, m, keep);
        status = DW_SOLVE(p, (const dw_qreal(*)[DW_NU])A, bq, m, x);
        keep = DW_BIT_MOTOR | DW_BIT_TORQUE | ((keep & DW_BIT_FRICTION) ? DW_BIT_NORMAL : 0);
    }
    if (status != DW_QP_OK)
        return DW_BIT_RELAXED; /* the law as it is; the motors clip it */
    /* ---- the second stage: the rest alone, closest to the law's, the shape kept */
    if (DW_NU > DW_NR) {
        dw_qreal lo = -DW_QINF, hi = DW_QINF;
        for (i = 0; i < m; i++) {
            const dw_qreal a2 = A[i][DW_NU > DW_NR ? DW_NR : 0];
            dw_qreal rest = bq[i];
            for (k = 0; k < DW_NR; k++)
                rest -= A[i][k] * x[k];
            if (a2 > DW_QP_COL) {
                const dw_qreal v = rest / a2;
                hi = v < hi ? v : hi;
            } else if (a2 < -DW_QP_COL) {
                const dw_qreal v = rest / a2;
                lo = v > lo ? v : lo;
            }
        }
        if (lo <= hi) {
            const dw_qreal v = lo > DW_Q(0.0) ? lo : DW_Q(0.0);
            x[DW_NU > DW_NR ? DW_NR : 0] = v < hi ? v : hi;
        }
    }
    /* ---- realize it */
    for (j = 0; j < DW_NQ; j++) {
        dw_qreal s = DW_Q(0.0);
        for (k = 0; k < DW_NU; k++)
            s += Lm[j][k] * x[k];
        ddq[j] += s;
    }
    for (i = 0; i < DW_NU; i++) {
        dw_qreal s = DW_Q(0.0);
        for (k = 0; k < DW_NU; k++)
            s += Um[i][k] * x[k];
        u[i] += s;
    }
    for (j = 0; j < DW_NQ; j++)
        ddq_[j] = (dw_real)ddq[j];
    for (i = 0; i < DW_NU; i++)
        u_[i] = (dw_real)u[i];
    bits = relaxed;
    for (i = 0; i < m; i++) {
        dw_qreal s = -bq[i];
        for (k = 0; k < DW_NU; k++)
            s += A[i][k] * x[k];
        if (s > -DW_QP_BOUND)
            bits |= bit[i];
    }
    return bits;
}

#endif
