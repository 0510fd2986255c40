/*
 * dw_controller.h -- a discwalker controller for one robot and one gait, as
 * the robot runs it: sensor readings in, motor torques out, once per sample.
 *
 * Written by `discwalker export`; the robot, the gait (its digest), the law
 * and every number are in dw_config.h and dw_tables.c next to this file.
 * C99, no heap, no mutable globals: all that changes is in one dw_state the
 * caller owns.  Needs only <math.h> (and <stdint.h> for the counts).
 *
 * Precision: double by default; compile with -DDW_FLOAT for float
 * (a Cortex-M4F has a single-precision FPU).  Time stays double.  The float
 * build computes its sines, cosines and exponentials in float arithmetic
 * alone (dw_mathf.h), so it gives the same bits on every IEEE-754 target
 * compiled with -ffp-contract=off; -DDW_LIBM_FLOAT takes the platform's
 * sinf/cosf/expf instead.  The constrained law's program (DW_CONSTRAINED,
 * dw_envelope.h) runs in float in the float build where it has two unknowns
 * (solved by enumeration), in double otherwise.
 *
 * ---- Units and frames ------------------------------------------------------
 * SI units: rad, rad/s, N m, s.  The walker is planar; x points forward
 * (the walking direction), z up, and every angle is a rotation about +y
 * measured from the world vertical: a body at angle theta leans its top
 * forward for theta > 0 (docs/robot-format.md, "Conventions").
 *
 * The robot's joints are the description's coordinates q = (q_d, q_r, ...,
 * q_N) *while leg A is the stance leg* (the MuJoCo model's hinges:
 * discwalker.description.mjcf): joint i (i < DW_NJ) is the relative angle
 * DW_JOINT_NAMES[i], read by an encoder, and the last coordinate q_N is the
 * absolute angle of leg A's stance body (leg A, or its shank with knees),
 * read by the IMU on that body.  dw_config.h lists what each joint measures.
 * While leg B stands the controller works in the relabeled coordinates
 * q = Delta_q q_joints (it keeps track of which leg stands); the torques it
 * returns are always the motors' torques on the joints, in the joints' own
 * positive directions.
 *
 * Encoders: angle = 2 pi (counts - DW_COUNTS_ZERO[i]) / DW_COUNTS_PER_REV[i]
 * (a negative count per revolution reverses the direction).
 *
 * ---- What one call does (dw_step) -----------------------------------------
 *  1. the leg switch: when the swing foot's contact switch is closed and the
 *     swing foot is more than DW_MIN_AHEAD ahead of the stance foot (the
 *     touchdown rule of the simulated robot), the step ends: the disc-speed
 *     regulation moves the momentum offset (paper's law, if exported with it),
 *     the step clock restarts, and the legs swap roles;
 *  2. the velocity estimate: a first-order low-pass on the backward
 *     difference of the angles, dq_k = a dq_{k-1} + (1 - a)(q_k - q_{k-1})/T
 *     (a = DW_ALPHA, T = DW_PERIOD; a sample that comes k periods after the
 *     last one counts as k periods: a lost sample is bridged, and counted);
 *     or, exported with the EKF (DW_EKF, `discwalker export --sensors ...`),
 *     the whole state (q, dq) estimated by the extended Kalman filter of
 *     dw_ekf.h from the encoders, the gyro, the accelerometer (and a tilt
 *     output) under the torques held over the last period; it detects the
 *     touchdown itself (step 1 is then its own: the swing foot's switch with
 *     the foot ahead *in its estimate*, its reset the impact map) and a lost
 *     sample is its prediction alone;
 *  3. the law (DW_LAW: the paper's two-level controller, classic HZD or the
 *     time-indexed baseline) on the model's D, C, G, giving u in the current
 *     labels; with DW_CONSTRAINED (exported with the motor model) the law's
 *     commanded accelerations realized within the motors' torque-speed lines,
 *     the torque limits, the disc-speed range and the friction cone
 *     (dw_envelope.h; D then carries the motors' reflected rotor inertias);
 *     optionally clipped to the torque limits (DW_SATURATE);
 *  4. u mapped to the joints' motors.
 * On any failure (non-finite input, time not advancing, a singular
 * decoupling matrix) it returns a nonzero DW_ERR_* code and the torques of
 * the last good sample (held), and keeps counting.
 */
#ifndef DW_CONTROLLER_H
#define DW_CONTROLLER_H

#include <math.h>
#include <stdint.h>

#ifdef DW_FLOAT
typedef float dw_real;
#define DW_C(x) ((float)(x))
#ifdef DW_LIBM_FLOAT /* the platform's: its last bits are its own */
#define DW_SIN sinf
#define DW_COS cosf
#define DW_EXP expf
#else /* the same bits on every target (dw_mathf.h) */
#include "dw_mathf.h"
#define DW_SIN dw_sinf
#define DW_COS dw_cosf
#define DW_EXP dw_expf
#endif
#define DW_SQRT sqrtf
#define DW_POW powf
#define DW_FABS fabsf
#define DW_FLOOR floorf
#else
typedef double dw_real;
#define DW_C(x) ((double)(x))
#define DW_SIN sin
#define DW_COS cos
#define DW_SQRT sqrt
#define DW_EXP exp
#define DW_POW pow
#define DW_FABS fabs
#define DW_FLOOR floor
#endif

#include "dw_config.h"
#include "dw_estimator.h"
#if DW_EKF
#include "dw_ekf.h"
#endif

/* return codes (the laws' codes are those of discwalker.control._kernels) */
#define DW_OK 0
#define DW_ERR_DECOUPLING 11   /* LgLf h singular (the decoupling pivot vanished) */
#define DW_ERR_ZERO_DYNAMICS 12 /* HZD: the zero dynamics' inertia vanished */
#define DW_ERR_INPUT 20        /* a non-finite sensor reading */
#define DW_ERR_TIME 21         /* the sample's time does not advance */

/* what the robot reads at a sample */
typedef struct {
    double t;                  /* [s] time of the sample (any monotonic clock) */
    int32_t counts[DW_NJ];     /* encoder counts of the joints (dw_config.h) */
    dw_real imu_pitch;         /* [rad] absolute angle of leg A's stance body (the
                                  filtered difference); with the EKF (DW_EKF) the IMU
                                  body's fused tilt output, read if the robot has one */
    uint32_t contact;          /* bit 0: foot A's switch closed, bit 1: foot B's */
    dw_real gyro;              /* [rad/s] the IMU body's rate (the EKF; else unused) */
    dw_real acc[2];            /* [m/s^2] the IMU's specific force, (forward, up) body
                                  axes (the EKF; else unused) */
} dw_sensors;

/* everything that changes, owned by the caller (initialize with dw_init) */
typedef struct {
    int started;               /* 0 until the first sample */
    int label;                 /* 0: leg A stands, 1: leg B stands */
    double t_prev;             /* [s] time of the last sample */
    double t_start;            /* [s] time of the last touchdown (step clock) */
    dw_real disc_start;        /* [rad] absolute disc angle at the last touchdown */
    dw_real sigma_offset;      /* [kg m^2/s] momentum offset (disc-speed regulation) */
    dw_real last_mean_disc;    /* [rad/s] mean absolute disc speed of the last step */
    dw_estimator est;          /* the velocity estimator's memory (dw_estimator.h) */
#if DW_EKF
    dw_ekf ekf;                /* the EKF's memory (dw_ekf.h): the estimate the law sees */
    dw_real q0[DW_NQ];         /* [rad] the known start configuration (dw_start_state) */
    int has_q0;                /* 1: q0 given; 0: the first sample's readings */
#endif
    dw_real dq0[DW_NQ];        /* [rad/s] the rates it starts from (dw_init) */
    dw_real torque[DW_NU];     /* [N m] the last good torques (held on a failure) */
    dw_real y[DW_NY];          /* the law's outputs at the last sample (DW_Y_NAMES) */
    int code;                  /* DW_OK or the last DW_ERR_* */
    int saturated;             /* 1: the last torques were clipped to the limits */
    int limited;               /* the constrained law's limits that bound at the last
                                  sample (bits of DW_BIT_*, dw_envelope.h; 0: none, or
                                  the plain law) */
    uint32_t steps;            /* touchdowns seen */
    uint32_t samples;          /* calls of dw_step */
    uint32_t missed;           /* samples bridged by the estimator (lost or late) */
    uint32_t failures;         /* calls that returned an error */
} dw_state;

/* Start: leg `stance` (0: A, 1: B) stands; `dq0` (joint order, NULL: at rest)
 * the rates the estimator starts from at the first sample. */
void dw_init(dw_state *s, int stance, const dw_real dq0[DW_NQ]);

/* One sample: sensors in, motor torques [N m] out (joint order).  Returns
 * DW_OK or a DW_ERR_* code (then `torque` holds the last good torques). */
int dw_step(dw_state *s, const dw_sensors *in, dw_real torque[DW_NU]);

#if DW_EKF
/* The EKF's start: the known start configuration q0 [rad] (joint order; the
 * rates are dw_init's dq0).  Without it the EKF starts on the first sample's
 * encoders and imu_pitch. */
void dw_start_state(dw_state *s, const dw_real q0[DW_NQ]);

/* dw_step after the encoder conversion (the EKF): the readings `r` (joint
 * angles as the encoders read them, gyro, accelerometer, tilt, switches). */
int dw_step_readings(dw_state *s, double t, const dw_readings *r, dw_real torque[DW_NU]);
#else
/* dw_step after the encoder conversion: `angles` are the joint angles and
 * the IMU pitch [rad] (joint order, q_N last). */
int dw_step_angles(dw_state *s, double t, const dw_real angles[DW_NQ], uint32_t contact,
                   dw_real torque[DW_NU]);
#endif

/* The law alone, on a state (q, dq) in the current labels (for a robot with
 * its own estimator): inputs u (current labels) and the outputs y.  Reads
 * the step clock and the momentum offset of `s`; changes nothing. */
int dw_law(const dw_state *s, double t, const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
           dw_real u[DW_NU], dw_real y[DW_NY]);

#if DW_CONSTRAINED
/* The constrained law's stage alone (dw_envelope.h): the law's ddq and u on
 * entry (current labels; D the mass matrix with the motors' reflected rotor
 * inertias, dh = h_r_ref'(q_N) and, for HZD with a disc, h_d'(q_N) last;
 * `steps` touchdowns since the start), those realized within the limits on
 * return.  Returns the bits of the limits that bound (DW_BIT_*; 0: untouched). */
int dw_envelope_apply(const dw_real q[DW_NQ], const dw_real dq[DW_NQ],
                      const dw_real D[DW_NQ * DW_NQ], uint32_t steps, const dw_real dh[DW_NR + 1],
                      dw_real ddq[DW_NQ], dw_real u[DW_NU]);
#endif

/* Joint angles [rad] of encoder counts (the conversion dw_step applies). */
void dw_angles_of_counts(const int32_t counts[DW_NJ], dw_real angles[DW_NJ]);

#endif
