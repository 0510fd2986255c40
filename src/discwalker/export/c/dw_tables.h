/*
 * dw_tables.h -- the constant tables of dw_tables.c (written by `discwalker
 * export`): the model's parameters, the packed gait, the gains, the
 * relabeling and the sensors' calibration.  Their layouts are named in
 * dw_config.h (DW_P_*, DW_G_*, DW_CH_*, DW_PC_*, DW_K_*).
 */
#ifndef DW_TABLES_H
#define DW_TABLES_H

#include "dw_controller.h"

/* the model's parameter vector p (discwalker.dynamics.codegen.PARAM_LAYOUT) */
extern const dw_real dw_params[DW_NP];
/* the packed gait (discwalker.gait.gait.Gait.pack; layout discwalker.gait._kernels) */
extern const dw_real dw_gait[DW_GAIT_LEN];
/* the controller block (discwalker.control._kernels.ctrl_layout): head, Kp, Kv */
extern const dw_real dw_ctrl[DW_CTRL_LEN];
/* Delta_q, row-major: q in leg B's labels = Delta_q q_joints */
extern const dw_real dw_relabel[DW_NQ * DW_NQ];
/* the disc's absolute angle = dw_disc_row . q (zeros without a disc) */
extern const dw_real dw_disc_row[DW_NQ];
/* [N m] the torque limits of the joints (used when DW_SATURATE) */
extern const dw_real dw_torque_limit[DW_NU];
/* binomial coefficients C(n, k) for n, k <= DW_DEG_MAX (the Bernstein basis) */
extern const dw_real dw_binomial[DW_DEG_MAX + 1][DW_DEG_MAX + 1];
#if DW_CONSTRAINED
/* the constrained law's limits (discwalker.control._kernels.envelope_layout,
 * offsets DW_EN_*): friction_steps, mu, min_normal [N], disc_max [rad/s],
 * disc_rate, advance_rate [1/s], eps, then per motor stall [N m], no_load
 * [rad/s], torque [N m] (INFINITY: none) */
extern const dw_real dw_envelope[DW_EN_LEN];
/* [kg m^2] the motors' reflected rotor inertias, added to D's actuated diagonal */
extern const dw_real dw_armature[DW_NU];
#endif
#if DW_EKF
/* the EKF's settings (offsets DW_EK_*: the settings of discwalker's estimator
 * block, control._estimator.estimator_layout): noise variances, gate, flags,
 * the IMU body's rows (label 0, then 1), the prior variances p0 */
extern const dw_real dw_ekf_cfg[DW_EK_LEN];
/* the torques' relabeling (Delta_q^-T)[:n-1, :n-1], row-major: u in leg B's
 * labels = dw_urel u in leg A's */
extern const dw_real dw_urel[DW_NU * DW_NU];
#endif
/* encoder calibration: counts per revolution and the count at angle 0 */
extern const int32_t dw_counts_per_rev[DW_NJ];
extern const int32_t dw_counts_zero[DW_NJ];

#endif
