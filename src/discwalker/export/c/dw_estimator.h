/*
 * dw_estimator.h -- the velocity estimator of the exported controller: the
 * filtered difference of discwalker/control/_sensors.py, a first-order
 * low-pass of cut-off f_c on the backward difference of the angles,
 *     dq_k = a dq_{k-1} + (1 - a) (q_k - q_{k-1}) / T,  a = exp(-2 pi f_c T),
 * in the joints' own coordinates (no relabeling at a leg switch: the map to
 * the labels is linear, so this is the Python estimator's estimate mapped).
 * Exported with a sensor suite (`discwalker export --sensors ...`) the state
 * is estimated by the EKF of dw_ekf.h instead, through its own interface
 * (dw_step_readings); this struct then stays unused in dw_state.
 */
#ifndef DW_ESTIMATOR_H
#define DW_ESTIMATOR_H

typedef struct {
    dw_real q_prev[DW_NQ]; /* [rad] joint angles and IMU pitch of the last sample */
    dw_real dq_hat[DW_NQ]; /* [rad/s] their estimated rates (joint order) */
} dw_estimator;

/* at the first sample: memory on `q`, rates `dq0` (NULL: at rest) */
void dw_estimator_start(dw_estimator *e, const dw_real q[DW_NQ], const dw_real dq0[DW_NQ]);
/* a sample `periods` (a whole number >= 1) periods DW_PERIOD after the last */
void dw_estimator_update(dw_estimator *e, const dw_real q[DW_NQ], int periods);

#endif
