/* example_main.c -- the minimal main loop: read the sensors, call dw_step,
 * command the motors, once per period DW_PERIOD.  The board functions
 * are the robot's; here they are stubs so that this file compiles and runs
 * (a robot standing still on leg A, 10 samples). */
#include <stdio.h>

#include "dw_controller.h"

static int sample;
static double board_wait_for_tick(void) { return sample * (double)DW_PERIOD; } /* [s] */
static void board_read_encoders(int32_t counts[DW_NJ]) { int i; for (i = 0; i < DW_NJ; i++) counts[i] = 0; }
static dw_real board_read_imu_pitch(void) { return DW_C(0.0); }                 /* [rad] */
static dw_real board_read_gyro(void) { return DW_C(0.0); }                      /* [rad/s] */
static void board_read_accelerometer(dw_real a[2]) { a[0] = DW_C(0.0); a[1] = DW_C(9.81); }
static uint32_t board_read_contacts(void) { return 1u; }                        /* foot A down */
static void board_set_torques(const dw_real torque[DW_NU]) { printf("%g\n", (double)torque[0]); }

int main(void)
{
    dw_state state;            /* all the controller's memory: no heap, no globals */
    dw_sensors in;
    dw_real torque[DW_NU];
    dw_init(&state, 0, NULL);  /* leg A stands, at rest */
    for (sample = 0; sample < 10; sample++) {
        in.t = board_wait_for_tick();
        board_read_encoders(in.counts);
        in.imu_pitch = board_read_imu_pitch();
        in.gyro = board_read_gyro();          /* read by the EKF (DW_EKF) only */
        board_read_accelerometer(in.acc);     /* (forward, up) [m/s^2], the EKF only */
        in.contact = board_read_contacts();
        if (dw_step(&state, &in, torque) != DW_OK) {
            /* torque holds the last good command; state.code says why */
        }
        board_set_torques(torque);
    }
    return 0;
}
