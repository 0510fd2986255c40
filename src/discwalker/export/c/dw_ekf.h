/*
 * dw_ekf.h -- the model-based state estimator of the exported controller:
 * the extended Kalman filter of discwalker/closedloop/_estimator.py (its
 * derivation: discwalker's docs/estimation.md), ported line by line.
 *
 * State x = (q, dq, b, y) (DW_NE = 2 DW_NQ + 2 entries) in the estimator's
 * labels (`label`: 0 while it believes leg A stands): q, dq as everywhere in
 * discwalker, b [rad/s] the gyro's bias, y [rad/s] the gyro's low-pass output
 * without the bias.  Once per sample (dw_ekf_update):
 *  1. predict over the period under the torques held over it: the swing
 *     dynamics D ddq + H = B u (the motors' armature on D's diagonal),
 *     x+ = x + T f + T^2/2 A f, P <- Phi P Phi^T + Q, Phi = I + T A, with
 *     A = df/dx by forward differences refreshed every DW_EK_JAC_EVERY samples
 *     from a touchdown, Q white accelerations (q_start until the first
 *     touchdown, q_acc from it on) and the bias's walk;
 *  2. the touchdown: the contact switch of the foot it believes swinging reads
 *     closed, DW_EK_LOCKOUT_N samples after the last one, that foot ahead by
 *     DW_EK_MIN_AHEAD in the estimate: the pseudo-measurement "the foot is on
 *     the ground", then the reset -- the estimate rewound to its own guard
 *     (Newton on the foot's height), the rigid impact map with its Jacobian by
 *     implicit differentiation (the saltation matrix), flowed on past it -- and
 *     the labels swap;
 *  3. the gyro's low-pass filter (a state), then sequential scalar updates:
 *     encoders, tilt output, gyro, accelerometer (its mean over the period read
 *     at the period's middle; gated, saturated readings skipped, and not used
 *     for DW_EK_BLANK_N samples after a touchdown).
 * Its settings (noise variances from the sensors' datasheets, gate, ...) are
 * the table dw_ekf_cfg[] (offsets DW_EK_*, the settings of discwalker's
 * estimator block).  Fixed arrays, no heap; dw_real (float with DW_FLOAT: its
 * Jacobian's difference step is then DW_EKF_FD_STEP = 3e-4, not 1e-6).
 */
#ifndef DW_EKF_H
#define DW_EKF_H

#include <stdint.h>

#define DW_NX (2 * DW_NQ)
#define DW_NE (2 * DW_NQ + 2)
#define DW_IB DW_NX       /* the gyro's bias */
#define DW_IG (DW_NX + 1) /* the gyro's filter output */

/* what the sensors read at a sample (the EKF's inputs) */
typedef struct {
    dw_real enc[DW_NJ]; /* [rad] the joints' angles as the encoders read them (joint order) */
    dw_real gyro;       /* [rad/s] the IMU body's rate (bias and filter included) */
    dw_real acc[2];     /* [m/s^2] specific force in the IMU body's (forward, up) axes */
    dw_real tilt;       /* [rad] a fused tilt output of the IMU body (if the robot has one) */
    uint32_t contact;   /* bit 0: foot A's switch closed, bit 1: foot B's */
} dw_readings;

/* the EKF's memory */
typedef struct {
    int label;                  /* the estimator's labels: 0 leg A stands */
    int since;                  /* samples since the last touchdown */
    dw_real xhat[DW_NE];        /* the estimate (q, dq, b, y), labels `label` */
    dw_real P[DW_NE * DW_NE];   /* its covariance, row-major */
    dw_real A[DW_NE * DW_NE];   /* df/dx (refreshed every DW_EK_JAC_EVERY samples) */
    dw_real hacc[2 * DW_NE];    /* the accelerometer's rows d h_acc / dx */
    dw_real zacc[2];            /* the accelerometer's predicted mean over the period */
    dw_real x0[DW_NE];          /* the point the measurements are linearized at */
    uint32_t touchdowns;        /* touchdowns detected */
    uint32_t rejected;          /* measurements gated out (or saturated) */
} dw_ekf;

/* Start on the known state x = (q, dq) (leg A standing: joint order), the
 * covariance diag(DW_EK_P0), a zero bias and the gyro filter on the body's rate. */
void dw_ekf_start(dw_ekf *e, const dw_real x[DW_NX]);

/* One sample: the readings `r` and the torques `u` [N m] applied over the last
 * period in the estimator's labels (its `label` before the call); `pending`
 * (robots without contact switches) a touchdown signal.  Returns 1 at a
 * detected touchdown (the labels then swapped), else 0. */
int dw_ekf_update(dw_ekf *e, const dw_readings *r, const dw_real u[DW_NU], int pending);

/* The prediction alone (a lost sample: the estimate flows on, P grows). */
void dw_ekf_predict(dw_ekf *e, const dw_real u[DW_NU]);

#endif
