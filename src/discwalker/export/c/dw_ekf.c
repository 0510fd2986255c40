/*
 * dw_ekf.c -- the extended Kalman filter of dw_ekf.h: a line-by-line port of
 * discwalker/closedloop/_estimator.py (ekf_predict, gyro_filter, ekf_measure,
 * touchdown_height, impact_reset, impact_map_jacobian, estimator_update) and
 * the linear algebra of discwalker/control/_estimator.py
 * (predict_covariance_mechanical, scalar_update, scalar_update_rows) and
 * discwalker/dynamics/_linalg.py (solve_inplace), the same operations in the
 * same order.  The kinematics (Jacobians, dJ/dt dq, dD/dq, Hessians) are
 * printed by sympy (dw_dynamics.c).
 */
#include "dw_controller.h"

#include "dw_dynamics.h"
#include "dw_tables.h"

#define CFG(k) (dw_ekf_cfg[DW_EK_##k])
#define M(a, i, j) ((a)[(i) * DW_NE + (j)])
#define JH 0 /* rows of dw_ekf_jacobians: the hip, the swing foot, the centre of mass */
#define JS 1
#define JC 2
#define JPX(k, a, j) (JP[(2 * (k) + (a)) * DW_NQ + (j)])

#ifdef DW_FLOAT
#define DW_EKF_FD_STEP DW_C(3e-4)
#else
#define DW_EKF_FD_STEP DW_C(1e-6)
#endif

static dw_real armature(int i)
{
#if DW_CONSTRAINED
    return dw_armature[i];
#else
    (void)i;
    return DW_C(0.0);
#endif
}

/* ---- linear algebra ----------------------------------------------------- */

/* b <- A^-1 b, A symmetric positive definite (lower triangle read): the
 * generated solve_mass's LDL^T, the same operations in the same order */
static void solve_mass(const dw_real A[DW_NQ * DW_NQ], dw_real b[DW_NQ])
{
    dw_real l[DW_NQ][DW_NQ], d[DW_NQ], e[DW_NQ], z[DW_NQ], x[DW_NQ];
    int i, j, k;
    for (j = 0; j < DW_NQ; j++) {
        dw_real s = A[j * DW_NQ + j];
        for (k = 0; k < j; k++)
            s = s - l[j][k] * l[j][k] * d[k];
        d[j] = s;
        e[j] = DW_C(1.0) / d[j];
        for (i = j + 1; i < DW_NQ; i++) {
            dw_real t = A[i * DW_NQ + j];
            for (k = 0; k < j; k++)
                t = t - l[i][k] * l[j][k] * d[k];
            l[i][j] = t * e[j];
        }
    }
    for (i = 0; i < DW_NQ; i++) {
        dw_real s = b[i];
        for (k = 0; k < i; k++)
            s = s - l[i][k] * z[k];
        z[i] = s;
    }
    for (i = DW_NQ - 1; i >= 0; i--) {
        dw_real s = z[i] * e[i];
        for (k = i + 1; k < DW_NQ; k++)
            s = s - l[k][i] * x[k];
        x[i] = s;
    }
    for (i = 0; i < DW_NQ; i++)
        b[i] = x[i];
}

/* A x = B in place (nb columns of B, row-major n x nb): Gaussian elimination
 * with partial pivoting (discwalker.dynamics._linalg.solve_inplace); returns
 * the smallest pivot relative to the largest entry (0: singular) */
static dw_real solve_inplace(int n, dw_real *A, int nb, dw_real *B)
{
    dw_real scale = DW_C(0.0), min_pivot = DW_C(INFINITY);
    int i, j, k;
    for (i = 0; i < n * n; i++)
        if (DW_FABS(A[i]) > scale)
            scale = DW_FABS(A[i]);
    if (scale == DW_C(0.0))
        return DW_C(0.0);
    for (k = 0; k < n; k++) {
        int piv = k;
        dw_real best = DW_FABS(A[k * n + k]), inv;
        for (i = k + 1; i < n; i++)
            if (DW_FABS(A[i * n + k]) > best) {
                best = DW_FABS(A[i * n + k]);
                piv = i;
            }
        if (best < min_pivot)
            min_pivot = best;
        if (best == DW_C(0.0))
            return DW_C(0.0);
        if (piv != k) {
            for (j = 0; j < n; j++) {
                const dw_real t = A[k * n + j];
                A[k * n + j] = A[piv * n + j];
                A[piv * n + j] = t;
            }
            for (j = 0; j < nb; j++) {
                const dw_real t = B[k * nb + j];
                B[k * nb + j] = B[piv * nb + j];
                B[piv * nb + j] = t;
            }
        }
        inv = DW_C(1.0) / A[k * n + k];
        for (i = k + 1; i < n; i++) {
            const dw_real f = A[i * n + k] * inv;
            if (f != DW_C(0.0)) {
                for (j = k + 1; j < n; j++)
                    A[i * n + j] -= f * A[k * n + j];
                for (j = 0; j < nb; j++)
                    B[i * nb + j] -= f * B[k * nb + j];
            }
        }
    }
    for (k = n - 1; k >= 0; k--) {
        const dw_real inv = DW_C(1.0) / A[k * n + k];
        for (j = 0; j < nb; j++) {
            dw_real s = B[k * nb + j];
            for (i = k + 1; i < n; i++)
                s -= A[k * n + i] * B[i * nb + j];
            B[k * nb + j] = s * inv;
        }
    }
    return min_pivot / scale;
}

/* the gated tail of both updates: with ph = P h and S = h P h + r, 0 when S is
 * not positive or the innovation is outside the gate, else x += ph innovation / S
 * and the symmetric P -= ph ph^T / S */
static int gated_update(dw_real x[DW_NE], dw_real P[DW_NE * DW_NE], const dw_real ph[DW_NE],
                        dw_real S, dw_real innovation, dw_real gate)
{
    int i, j;
    if (!(S > DW_C(0.0)))
        return 0;
    if (gate > DW_C(0.0) && innovation * innovation > gate * S)
        return 0;
    for (i = 0; i < DW_NE; i++)
        x[i] += ph[i] * innovation / S;
    for (i = 0; i < DW_NE; i++)
        for (j = i; j < DW_NE; j++) {
            const dw_real v = M(P, i, j) - ph[i] * ph[j] / S;
            M(P, i, j) = v;
            M(P, j, i) = v;
        }
    return 1;
}

/* the Kalman update by z = h . x + v, v ~ N(0, r) (scalar_update); 0 when gated */
static int scalar_update(dw_real x[DW_NE], dw_real P[DW_NE * DW_NE], const dw_real h[DW_NE],
                         dw_real innovation, dw_real r, dw_real gate)
{
    dw_real ph[DW_NE], S = r;
    int i, j;
    for (i = 0; i < DW_NE; i++) {
        dw_real s = DW_C(0.0);
        for (j = 0; j < DW_NE; j++)
            s += M(P, i, j) * h[j];
        ph[i] = s;
    }
    for (i = 0; i < DW_NE; i++)
        S += h[i] * ph[i];
    return gated_update(x, P, ph, S, innovation, gate);
}

/* scalar_update for h = e_i0 (i1 < 0) or e_i0 + e_i1 (scalar_update_rows) */
static int scalar_update_rows(dw_real x[DW_NE], dw_real P[DW_NE * DW_NE], int i0, int i1,
                              dw_real innovation, dw_real r, dw_real gate)
{
    dw_real ph[DW_NE], S;
    int i;
    if (i1 >= 0)
        S = r + M(P, i0, i0) + DW_C(2.0) * M(P, i0, i1) + M(P, i1, i1);
    else
        S = r + M(P, i0, i0);
    for (i = 0; i < DW_NE; i++)
        ph[i] = M(P, i, i0) + (i1 >= 0 ? M(P, i, i1) : DW_C(0.0));
    return gated_update(x, P, ph, S, innovation, gate);
}

/* P <- Phi P Phi^T + Q, Phi = I + T A (predict_covariance_mechanical): A's
 * rows of d ddq / d(q, dq) are A[DW_NQ + i][0 .. DW_NX); the white
 * accelerations' intensity q_start until the first touchdown, q_acc from it
 * on (process_noise_now) */
static void predict_covariance(dw_real P[DW_NE * DW_NE], const dw_real A[DW_NE * DW_NE], dw_real T,
                               uint32_t touchdowns)
{
    enum { n = DW_NQ, m = DW_NX };
    dw_real tmp[DW_NE * DW_NE];
    const dw_real q_acc = touchdowns > 0 ? CFG(Q_ACC) : CFG(Q_START), q_bias = CFG(Q_BIAS);
    int i, j, k;
    for (j = 0; j < DW_NE; j++) {
        for (i = 0; i < n; i++)
            M(tmp, i, j) = M(P, i, j) + T * M(P, n + i, j);
        for (i = 0; i < n; i++) {
            dw_real s = DW_C(0.0);
            for (k = 0; k < m; k++)
                s += M(A, n + i, k) * M(P, k, j);
            M(tmp, n + i, j) = M(P, n + i, j) + T * s;
        }
        for (i = m; i < DW_NE; i++)
            M(tmp, i, j) = M(P, i, j);
    }
    for (i = 0; i < DW_NE; i++) {
        for (j = 0; j < n; j++)
            M(P, i, j) = M(tmp, i, j) + T * M(tmp, i, n + j);
        for (j = 0; j < n; j++) {
            dw_real s = DW_C(0.0);
            for (k = 0; k < m; k++)
                s += M(A, n + j, k) * M(tmp, i, k);
            M(P, i, n + j) = M(tmp, i, n + j) + T * s;
        }
        for (j = m; j < DW_NE; j++)
            M(P, i, j) = M(tmp, i, j);
    }
    for (i = 0; i < DW_NE; i++)
        for (j = i + 1; j < DW_NE; j++) {
            const dw_real v = DW_C(0.5) * (M(P, i, j) + M(P, j, i));
            M(P, i, j) = v;
            M(P, j, i) = v;
        }
    for (i = 0; i < n; i++) {
        M(P, i, i) += q_acc * (T * T * T) / DW_C(3.0);
        M(P, i, n + i) += q_acc * (T * T) / DW_C(2.0);
        M(P, n + i, i) += q_acc * (T * T) / DW_C(2.0);
        M(P, n + i, n + i) += q_acc * T;
    }
    M(P, m, m) += q_bias * T;
}

/* ---- the model ------------------------------------------------------------ */

/* the swing-phase accelerations under u: D ddq + H = B u, armature on D */
static void model_accel(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real u[DW_NU],
                        dw_real ddq[DW_NQ])
{
    dw_real D[DW_NQ * DW_NQ], H[DW_NQ], GN;
    int i;
    dw_dynamics(q, dq, dw_params, D, H, &GN);
    for (i = 0; i < DW_NU; i++)
        D[i * DW_NQ + i] += armature(i);
    for (i = 0; i < DW_NQ; i++)
        ddq[i] = -H[i];
    for (i = 0; i < DW_NU; i++)
        ddq[i] += u[i];
    solve_mass(D, ddq);
}

/* out = (dq, ddq) at x under u */
static void flow_of(const dw_real x[DW_NX], const dw_real u[DW_NU], dw_real out[DW_NX])
{
    int i;
    model_accel(x, x + DW_NQ, u, out + DW_NQ);
    for (i = 0; i < DW_NQ; i++)
        out[i] = x[DW_NQ + i];
}

/* out: x advanced by dt (either sign), one step of Heun's method */
static void heun(const dw_real x[DW_NX], const dw_real u[DW_NU], dw_real dt, dw_real out[DW_NX])
{
    dw_real k1[DW_NX], k2[DW_NX];
    int i;
    flow_of(x, u, k1);
    for (i = 0; i < DW_NX; i++)
        out[i] = x[i] + dt * k1[i];
    flow_of(out, u, k2);
    for (i = 0; i < DW_NX; i++)
        out[i] = x[i] + DW_C(0.5) * dt * (k1[i] + k2[i]);
}

/* the accelerometer's specific force (forward, up) at the hip (imu_force);
 * JP: dw_ekf_jacobians at q (computed here when `kinematics`) */
static void imu_force(const dw_real q[DW_NQ], const dw_real dq[DW_NQ], const dw_real ddq[DW_NQ],
                      const dw_real *row, dw_real JP[3 * 2 * DW_NQ], int kinematics,
                      dw_real *af, dw_real *au)
{
    dw_real JD[2], ax, az, th = DW_C(0.0), c, s;
    int j;
    if (kinematics)
        dw_ekf_jacobians(q, dw_params, JP);
    dw_hip_jdot(q, dq, dw_params, JD);
    ax = JD[0];
    az = JD[1] + dw_params[DW_P_GRAVITY];
    for (j = 0; j < DW_NQ; j++) {
        ax += JPX(JH, 0, j) * ddq[j];
        az += JPX(JH, 1, j) * ddq[j];
        th += row[j] * q[j];
    }
    c = DW_COS(th);
    s = DW_SIN(th);
    *af = ax * c - az * s;
    *au = ax * s + az * c;
}

/* (height, ahead, normal velocity) of the swing foot on the model's ground
 * line; JP: dw_ekf_jacobians at q on return */
static void swing_foot_state(const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                             dw_real JP[3 * 2 * DW_NQ], dw_real *height, dw_real *ahead,
                             dw_real *vn)
{
    dw_real r[2], vx = DW_C(0.0), vz = DW_C(0.0);
    int j;
    dw_swing_foot(q, dw_params, r);
    dw_ekf_jacobians(q, dw_params, JP);
    for (j = 0; j < DW_NQ; j++) {
        vx += JPX(JS, 0, j) * dq[j];
        vz += JPX(JS, 1, j) * dq[j];
    }
    *height = r[0] * DW_SIN_SLOPE + r[1] * DW_COS_SLOPE;
    *ahead = r[0] * DW_COS_SLOPE - r[1] * DW_SIN_SLOPE;
    *vn = vx * DW_SIN_SLOPE + vz * DW_COS_SLOPE;
}

/* the rigid plastic impact with relabeling at (q, dq) and its Jacobian
 * (impact_map_jacobian): xp (the first DW_NX entries), J (DW_NE x DW_NE).
 * Returns the smallest relative pivot (0: singular). */
static dw_real impact_map_jacobian(const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                                   dw_real xp[DW_NE], dw_real J[DW_NE * DW_NE])
{
    enum { n = DW_NQ, m = DW_NQ + 2, nk = DW_NQ + 4 };
    dw_real D[DW_NQ * DW_NQ], H[DW_NQ], GN, JP[3 * 2 * DW_NQ];
    dw_real dD[DW_NQ * DW_NQ * DW_NQ], HS[2 * 2 * DW_NQ * DW_NQ];
    dw_real De[m * m], K[nk * nk], Kc[nk * nk], z[nk], rhs[nk * 2 * DW_NQ];
    dw_real dDe[m * m], dK[nk * nk], piv;
    const dw_real mt = DW_TOTAL_MASS;
    int i, j, k, a;
#define HSX(c, a_, i_, j_) (HS[((2 * (c) + (a_)) * n + (i_)) * n + (j_)])
    dw_dynamics(q, dq, dw_params, D, H, &GN);
    for (i = 0; i < DW_NU; i++)
        D[i * n + i] += armature(i);
    dw_ekf_jacobians(q, dw_params, JP);
    dw_impact_derivatives(q, dw_params, dD, HS);
    for (i = 0; i < m * m; i++)
        De[i] = DW_C(0.0);
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++)
            De[i * m + j] = D[i * n + j];
        for (a = 0; a < 2; a++) {
            De[i * m + n + a] = mt * JPX(JC, a, i);
            De[(n + a) * m + i] = mt * JPX(JC, a, i);
        }
    }
    De[n * m + n] = mt;
    De[(n + 1) * m + n + 1] = mt;
    for (i = 0; i < nk * nk; i++)
        K[i] = DW_C(0.0);
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++)
            K[i * nk + j] = De[i * m + j];
    for (a = 0; a < 2; a++) {
        for (j = 0; j < n; j++) {
            K[(m + a) * nk + j] = JPX(JS, a, j);
            K[j * nk + m + a] = -JPX(JS, a, j);
        }
        K[(m + a) * nk + n + a] = DW_C(1.0);
        K[(n + a) * nk + m + a] = DW_C(-1.0);
    }
    for (i = 0; i < nk * nk; i++)
        Kc[i] = K[i];
    for (i = 0; i < nk; i++)
        z[i] = DW_C(0.0);
    for (i = 0; i < m; i++)
        for (j = 0; j < n; j++)
            z[i] += De[i * m + j] * dq[j];
    piv = solve_inplace(nk, Kc, 1, z);
    if (piv == DW_C(0.0))
        return DW_C(0.0);
    for (i = 0; i < nk * 2 * n; i++)
        rhs[i] = DW_C(0.0);
    for (k = 0; k < n; k++) {
        for (i = 0; i < m * m; i++)
            dDe[i] = DW_C(0.0);
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++)
                dDe[i * m + j] = dD[(k * n + i) * n + j];
            for (a = 0; a < 2; a++) {
                dDe[i * m + n + a] = mt * HSX(0, a, i, k);
                dDe[(n + a) * m + i] = mt * HSX(0, a, i, k);
            }
        }
        for (i = 0; i < nk * nk; i++)
            dK[i] = DW_C(0.0);
        for (i = 0; i < m; i++)
            for (j = 0; j < m; j++)
                dK[i * nk + j] = dDe[i * m + j];
        for (a = 0; a < 2; a++)
            for (j = 0; j < n; j++) {
                dK[(m + a) * nk + j] = HSX(1, a, j, k);
                dK[j * nk + m + a] = -HSX(1, a, j, k);
            }
        for (i = 0; i < nk; i++) {
            dw_real v = DW_C(0.0);
            if (i < m)
                for (j = 0; j < n; j++)
                    v += dDe[i * m + j] * dq[j];
            for (j = 0; j < nk; j++)
                v -= dK[i * nk + j] * z[j];
            rhs[i * 2 * n + k] = v;
        }
        for (i = 0; i < m; i++)
            rhs[i * 2 * n + n + k] = De[i * m + k];
    }
    for (i = 0; i < nk * nk; i++)
        Kc[i] = K[i];
    solve_inplace(nk, Kc, 2 * n, rhs);
    for (i = 0; i < DW_NE * DW_NE; i++)
        J[i] = DW_C(0.0);
    for (i = 0; i < n; i++) {
        dw_real aq = DW_C(0.0), v = DW_C(0.0);
        for (j = 0; j < n; j++) {
            aq += dw_relabel[i * n + j] * q[j];
            v += dw_relabel[i * n + j] * z[j];
            M(J, i, j) = dw_relabel[i * n + j];
        }
        xp[i] = aq;
        xp[n + i] = v;
        for (k = 0; k < 2 * n; k++) {
            dw_real s = DW_C(0.0);
            for (j = 0; j < n; j++)
                s += dw_relabel[i * n + j] * rhs[j * 2 * n + k];
            M(J, n + i, k) = s;
        }
    }
    M(J, DW_IB, DW_IB) = DW_C(1.0);
    M(J, DW_IG, DW_IG) = DW_C(1.0);
    return piv;
#undef HSX
}

/* ---- the filter ----------------------------------------------------------- */

void dw_ekf_start(dw_ekf *e, const dw_real x[DW_NX])
{
    dw_real w = DW_C(0.0);
    int i, j;
    for (i = 0; i < DW_NX; i++)
        e->xhat[i] = x[i];
    e->xhat[DW_IB] = DW_C(0.0);
    for (j = 0; j < DW_NQ; j++)
        w += CFG(IMU_ROW + j) * x[DW_NQ + j];
    e->xhat[DW_IG] = w;
    for (i = 0; i < DW_NE * DW_NE; i++) {
        e->P[i] = DW_C(0.0);
        e->A[i] = DW_C(0.0);
    }
    for (i = 0; i < DW_NE; i++) {
        M(e->P, i, i) = CFG(P0 + i);
        e->x0[i] = e->xhat[i];
    }
    for (i = 0; i < 2 * DW_NE; i++)
        e->hacc[i] = DW_C(0.0);
    e->zacc[0] = e->zacc[1] = DW_C(0.0);
    e->label = 0;
    e->since = 0;
    e->touchdowns = 0;
    e->rejected = 0;
}

/* ekf_predict: the estimate over one period under u, its covariance, the
 * accelerometer's rows and its predicted mean over the period */
static void predict(dw_ekf *e, const dw_real u[DW_NU])
{
    const dw_real T = CFG(PERIOD);
    const int use_acc = CFG(USE_ACC) != DW_C(0.0);
    const dw_real *row = &CFG(IMU_ROW + e->label * DW_NQ);
    dw_real *x = e->xhat;
    dw_real k1[DW_NX], k2[DW_NX], xt[DW_NX], JP[3 * 2 * DW_NQ];
    const int refresh = e->since % (int)CFG(JAC_EVERY) == 0;
    int i, j, jj;
    flow_of(x, u, k1);
    if (use_acc)
        imu_force(x, x + DW_NQ, k1 + DW_NQ, row, JP, 1, &e->zacc[0], &e->zacc[1]);
    if (refresh) {
        for (i = 0; i < DW_NE * DW_NE; i++)
            e->A[i] = DW_C(0.0);
        for (i = 0; i < 2 * DW_NE; i++)
            e->hacc[i] = DW_C(0.0);
        for (i = 0; i < DW_NQ; i++)
            M(e->A, i, DW_NQ + i) = DW_C(1.0);
        for (jj = 0; jj < DW_NX; jj++) { /* the speeds first: the Jacobians stay */
            dw_real h;
            j = (jj + DW_NQ) % DW_NX;
            if (DW_HAS_DISC && (j == 0 || j == DW_NQ))
                continue; /* the disc's cyclic angle and its speed */
            h = DW_EKF_FD_STEP * (DW_FABS(x[j]) > DW_C(1.0) ? DW_FABS(x[j]) : DW_C(1.0));
            for (i = 0; i < DW_NX; i++)
                xt[i] = x[i];
            xt[j] += h;
            model_accel(xt, xt + DW_NQ, u, k2 + DW_NQ);
            for (i = 0; i < DW_NQ; i++)
                M(e->A, DW_NQ + i, j) = (k2[DW_NQ + i] - k1[DW_NQ + i]) / h;
            if (use_acc) {
                dw_real af, au;
                imu_force(xt, xt + DW_NQ, k2 + DW_NQ, row, JP, j < DW_NQ, &af, &au);
                e->hacc[j] = (af - e->zacc[0]) / h;
                e->hacc[DW_NE + j] = (au - e->zacc[1]) / h;
            }
        }
    }
    for (i = 0; i < DW_NQ; i++) {
        dw_real af = DW_C(0.0);
        for (j = 0; j < DW_NX; j++)
            af += M(e->A, DW_NQ + i, j) * k1[j];
        xt[i] = x[i] + T * k1[i] + DW_C(0.5) * T * T * k1[DW_NQ + i];
        xt[DW_NQ + i] = x[DW_NQ + i] + T * k1[DW_NQ + i] + DW_C(0.5) * T * T * af;
    }
    if (use_acc) {
        int a;
        for (a = 0; a < 2; a++) {
            dw_real dz = DW_C(0.0);
            for (j = 0; j < DW_NX; j++)
                dz += e->hacc[a * DW_NE + j] * (xt[j] - x[j]);
            e->zacc[a] += DW_C(0.5) * dz;
        }
    }
    for (i = 0; i < DW_NX; i++)
        x[i] = xt[i];
    for (i = 0; i < DW_NE; i++)
        e->x0[i] = x[i];
    predict_covariance(e->P, e->A, T, e->touchdowns);
}

void dw_ekf_predict(dw_ekf *e, const dw_real u[DW_NU])
{
    predict(e, u);
    e->since += 1;
}

/* gyro_filter: y <- a y + (1 - a) row . dq, P <- M P M^T + (1 - a)^2 s_in^2 e_y e_y^T */
static void gyro_filter(dw_ekf *e)
{
    dw_real *x = e->xhat, *P = e->P;
    dw_real mrow[DW_NE], pm[DW_NE], w = DW_C(0.0), s;
    const dw_real a = CFG(GYRO_POLE);
    const dw_real *row = &CFG(IMU_ROW + e->label * DW_NQ);
    int j, k;
    for (j = 0; j < DW_NE; j++)
        mrow[j] = DW_C(0.0);
    for (j = 0; j < DW_NQ; j++)
        mrow[DW_NQ + j] = (DW_C(1.0) - a) * row[j];
    mrow[DW_IG] = a;
    for (j = 0; j < DW_NQ; j++)
        w += row[j] * x[DW_NQ + j];
    x[DW_IG] = a * x[DW_IG] + (DW_C(1.0) - a) * w;
    for (j = 0; j < DW_NE; j++) {
        s = DW_C(0.0);
        for (k = 0; k < DW_NE; k++)
            s += mrow[k] * M(P, k, j);
        pm[j] = s;
    }
    s = DW_C(0.0);
    for (k = 0; k < DW_NE; k++)
        s += pm[k] * mrow[k];
    for (j = 0; j < DW_NE; j++) {
        M(P, DW_IG, j) = pm[j];
        M(P, j, DW_IG) = pm[j];
    }
    M(P, DW_IG, DW_IG) = s + (DW_C(1.0) - a) * (DW_C(1.0) - a) * CFG(GYRO_IN_VAR);
}

/* ekf_measure: encoders (qe, the estimator's labels), tilt, gyro, accelerometer */
static void measure(dw_ekf *e, const dw_readings *r, const dw_real qe[DW_NU])
{
    dw_real *x = e->xhat, *P = e->P, h[DW_NE], pred;
    const dw_real gate = CFG(GATE);
    const dw_real *row = &CFG(IMU_ROW + e->label * DW_NQ);
    const int blank = (dw_real)e->since < CFG(BLANK_N);
    int i, j, a;
    if (CFG(USE_ENC) != DW_C(0.0))
        for (i = 0; i < DW_NU; i++)
            scalar_update_rows(x, P, i, -1, qe[i] - x[i], CFG(R_ENC + i), DW_C(0.0));
    if (CFG(USE_TILT) != DW_C(0.0)) {
        pred = DW_C(0.0);
        for (j = 0; j < DW_NE; j++)
            h[j] = DW_C(0.0);
        for (j = 0; j < DW_NQ; j++) {
            h[j] = row[j];
            pred += row[j] * x[j];
        }
        if (!scalar_update(x, P, h, r->tilt - pred, CFG(R_TILT), gate))
            e->rejected += 1;
    }
    if (CFG(USE_GYRO) != DW_C(0.0)) { /* z = y + b */
        pred = x[DW_IB] + x[DW_IG];
        if (!scalar_update_rows(x, P, DW_IB, DW_IG, r->gyro - pred, CFG(R_GYRO), gate))
            e->rejected += 1;
    }
    if (CFG(USE_ACC) != DW_C(0.0) && !blank)
        for (a = 0; a < 2; a++) {
            const dw_real z = r->acc[a];
            if (DW_FABS(z) >= DW_C(0.999) * DW_ACC_RANGE) { /* saturated: no information */
                e->rejected += 1;
                continue;
            }
            pred = e->zacc[a];
            for (j = 0; j < DW_NE; j++) {
                h[j] = e->hacc[a * DW_NE + j];
                pred += h[j] * (x[j] - e->x0[j]);
            }
            if (!scalar_update(x, P, h, z - pred, CFG(R_ACC), gate))
                e->rejected += 1;
        }
}

/* touchdown_height: the pseudo-measurement "the swing foot is on the ground" */
static void touchdown_height(dw_ekf *e)
{
    dw_real *x = e->xhat, h[DW_NE], JP[3 * 2 * DW_NQ], height, ahead, vn, tm, var_tau, r;
    int j;
    swing_foot_state(x, x + DW_NQ, JP, &height, &ahead, &vn);
    for (j = 0; j < DW_NE; j++)
        h[j] = DW_C(0.0);
    for (j = 0; j < DW_NQ; j++)
        h[j] = JPX(JS, 0, j) * DW_SIN_SLOPE + JPX(JS, 1, j) * DW_COS_SLOPE;
    tm = CFG(TAU_MEAN);
    var_tau = CFG(TAU_SQ) - tm * tm;
    r = CFG(R_HEIGHT) + vn * vn * var_tau;
    if (!scalar_update(x, e->P, h, -(height - vn * tm), r, CFG(GATE)))
        e->rejected += 1;
}

/* impact_reset: the estimate rewound to its guard, the impact map, flowed on;
 * P <- J P J^T + Q_impact with J the saltation matrix.  u: the torques in
 * the old labels.  Returns 0 where the impact map is singular. */
static int impact_reset(dw_ekf *e, const dw_real u[DW_NU])
{
    dw_real *x = e->xhat, *P = e->P, *J = e->A, *xp = e->x0;
    dw_real Q[DW_NE * DW_NE], tmp[DW_NE * DW_NE], xg[DW_NX], up[DW_NU], fm[DW_NX], fp[DW_NX];
    dw_real grad[DW_NE], JP[3 * 2 * DW_NQ], tau = DW_C(0.0), height, ahead, vn;
    const int timed = CFG(TIMED) != DW_C(0.0);
    int i, j, k, it;
    for (i = 0; i < DW_NE; i++)
        grad[i] = DW_C(0.0);
    for (i = 0; i < DW_NX; i++)
        xg[i] = x[i];
    if (timed)
        for (it = 0; it < 3; it++) {
            swing_foot_state(xg, xg + DW_NQ, JP, &height, &ahead, &vn);
            if (!(vn < DW_C(0.0)))
                break;
            tau = tau + height / vn;
            if (tau < -CFG(TAU_MAX))
                tau = -CFG(TAU_MAX);
            if (tau > CFG(TAU_MAX))
                tau = CFG(TAU_MAX);
            heun(x, u, -tau, xg);
        }
    if (impact_map_jacobian(xg, xg + DW_NQ, xp, J) == DW_C(0.0))
        return 0;
    xp[DW_IB] = x[DW_IB];
    xp[DW_IG] = x[DW_IG];
    for (i = 0; i < DW_NU; i++) {
        dw_real a = DW_C(0.0);
        for (j = 0; j < DW_NU; j++)
            a += dw_urel[i * DW_NU + j] * u[j];
        up[i] = a;
    }
    flow_of(xg, u, fm);
    flow_of(xp, up, fp);
    for (i = 0; i < DW_NX; i++) { /* w = f+ - J_Delta f- (into fp) */
        dw_real s = DW_C(0.0);
        for (j = 0; j < DW_NX; j++)
            s += M(J, i, j) * fm[j];
        fp[i] -= s;
    }
    for (i = 0; i < DW_NE * DW_NE; i++)
        Q[i] = DW_C(0.0);
    for (i = 0; i < DW_NQ; i++)
        M(Q, DW_NQ + i, DW_NQ + i) = CFG(IMP_VAR);
    if (timed) {
        dw_real vg = DW_C(0.0);
        swing_foot_state(xg, xg + DW_NQ, JP, &height, &ahead, &vn);
        for (j = 0; j < DW_NQ; j++) {
            grad[j] = JPX(JS, 0, j) * DW_SIN_SLOPE + JPX(JS, 1, j) * DW_COS_SLOPE;
            vg += grad[j] * fm[j];
        }
        if (vg < DW_C(0.0))
            for (i = 0; i < DW_NX; i++)
                for (j = 0; j < DW_NQ; j++)
                    M(J, i, j) += fp[i] * grad[j] / vg;
    } else {
        for (i = 0; i < DW_NX; i++)
            for (j = 0; j < DW_NX; j++)
                M(Q, i, j) += CFG(TAU_SQ) * fp[i] * fp[j];
    }
    for (i = 0; i < DW_NE; i++) /* P <- J P J^T + Q */
        for (j = 0; j < DW_NE; j++) {
            dw_real s = DW_C(0.0);
            for (k = 0; k < DW_NE; k++)
                s += M(J, i, k) * M(P, k, j);
            M(tmp, i, j) = s;
        }
    for (i = 0; i < DW_NE; i++)
        for (j = i; j < DW_NE; j++) {
            dw_real s = M(Q, i, j);
            for (k = 0; k < DW_NE; k++)
                s += M(tmp, i, k) * M(J, j, k);
            M(P, i, j) = s;
            M(P, j, i) = s;
        }
    if (timed) {
        heun(xp, up, tau, x);
        x[DW_IB] = xp[DW_IB];
        x[DW_IG] = xp[DW_IG];
    } else {
        for (i = 0; i < DW_NE; i++)
            x[i] = xp[i];
    }
    return 1;
}

int dw_ekf_update(dw_ekf *e, const dw_readings *r, const dw_real u[DW_NU], int pending)
{
    dw_real qe[DW_NU];
    int touched = 0, i, j;
    predict(e, u);
    e->since += 1;
    if (CFG(USE_CONTACT) != DW_C(0.0)) {
        const uint32_t swing_bit = e->label ? 1u : 2u;
        if ((r->contact & swing_bit) && (dw_real)e->since >= CFG(LOCKOUT_N)) {
            dw_real JP[3 * 2 * DW_NQ], height, ahead, vn;
            swing_foot_state(e->xhat, e->xhat + DW_NQ, JP, &height, &ahead, &vn);
            touched = ahead > CFG(MIN_AHEAD);
        }
    } else {
        touched = pending != 0;
    }
    if (touched) {
        e->since = 0;
        e->touchdowns += 1;
        if (CFG(USE_HEIGHT) != DW_C(0.0))
            touchdown_height(e);
        impact_reset(e, u);
        e->label = 1 - e->label;
    }
    for (i = 0; i < DW_NU; i++) { /* the encoders in the estimator's labels */
        if (e->label == 0) {
            qe[i] = r->enc[i];
        } else {
            dw_real a = DW_C(0.0);
            for (j = 0; j < DW_NU; j++)
                a += dw_relabel[i * DW_NQ + j] * r->enc[j];
            qe[i] = a;
        }
    }
    if (CFG(USE_GYRO) != DW_C(0.0))
        gyro_filter(e);
    measure(e, r, qe);
    return touched;
}
