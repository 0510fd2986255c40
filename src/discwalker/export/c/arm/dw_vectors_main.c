/*
 * dw_vectors_main.c -- the exported controller on a fixed set of inputs
 * (dw_vectors.h, written by discwalker.export.arm): dw_step over a recorded
 * sequence of sensor readings (a walk through a touchdown), then dw_law on
 * fixed states; prints every torque ("%.9g": a float's exact decimal) so the
 * Cortex-M4F's output can be compared with the host's float build line by
 * line.  Built with -DDW_ARM_TIMING for the M4 (QEMU, -icount shift=0: the
 * virtual clock counts instructions), it also times each call with SysTick
 * and prints the instruction counts, calibrated on a loop of known length.
 */
#include <stdio.h>

#include "dw_controller.h"
#include "dw_vectors.h"

#ifdef DW_ARM_TIMING
#include <stdint.h>
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define TICKS(a, b) (((a) - (b)) & 0xFFFFFFu) /* SysTick counts down, 24 bits */
/* exactly 2 n instructions */
static void spin(uint32_t n) { __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc"); }
static uint32_t step_ticks[DW_V_STEPS], law_ticks[DW_V_LAWS];
#endif

static dw_real step_torque[DW_V_STEPS][DW_NU], law_torque[DW_V_LAWS][DW_NU];
static int step_code[DW_V_STEPS], law_code[DW_V_LAWS];

int main(void)
{
    dw_state s;
    int k, i;
#ifdef DW_ARM_TIMING
    uint32_t a, b, spin_ticks;
    const uint32_t spins = 1000000u;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0u;
    SYST_CSR = 5u; /* the processor clock, no interrupt */
    a = SYST_CVR;
    spin(spins);
    b = SYST_CVR;
    spin_ticks = TICKS(a, b);
#endif
    dw_init(&s, 0, dw_v_dq0);
#if DW_EKF
    dw_start_state(&s, dw_v_q0);
#endif
    for (k = 0; k < DW_V_STEPS; k++) {
        dw_sensors in;
        in.t = dw_v_t[k];
        for (i = 0; i < DW_NJ; i++)
            in.counts[i] = dw_v_counts[k][i];
        in.imu_pitch = dw_v_imu[k];
        in.contact = dw_v_contact[k];
#if DW_EKF
        in.gyro = dw_v_gyro[k];
        in.acc[0] = dw_v_acc[k][0];
        in.acc[1] = dw_v_acc[k][1];
#else
        in.gyro = in.acc[0] = in.acc[1] = DW_C(0.0);
#endif
#ifdef DW_ARM_TIMING
        a = SYST_CVR;
        step_code[k] = dw_step(&s, &in, step_torque[k]);
        b = SYST_CVR;
        step_ticks[k] = TICKS(a, b);
#else
        step_code[k] = dw_step(&s, &in, step_torque[k]);
#endif
    }
    for (k = 0; k < DW_V_LAWS; k++) {
        dw_real y[DW_NY];
#ifdef DW_ARM_TIMING
        a = SYST_CVR;
        law_code[k] = dw_law(&s, dw_v_law_t[k], dw_v_law_q[k], dw_v_law_dq[k], law_torque[k], y);
        b = SYST_CVR;
        law_ticks[k] = TICKS(a, b);
#else
        law_code[k] = dw_law(&s, dw_v_law_t[k], dw_v_law_q[k], dw_v_law_dq[k], law_torque[k], y);
#endif
    }
    for (k = 0; k < DW_V_STEPS; k++) {
        printf("step %d %d", k, step_code[k]);
        for (i = 0; i < DW_NU; i++)
            printf(" %.9g", (double)step_torque[k][i]);
        printf("\n");
    }
    for (k = 0; k < DW_V_LAWS; k++) {
        printf("law %d %d", k, law_code[k]);
        for (i = 0; i < DW_NU; i++)
            printf(" %.9g", (double)law_torque[k][i]);
        printf("\n");
    }
    printf("steps %lu label %d\n", (unsigned long)s.steps, s.label);
#ifdef DW_ARM_TIMING
    printf("calibration %lu instructions %lu ticks\n", (unsigned long)(2u * spins),
           (unsigned long)spin_ticks);
    for (k = 0; k < DW_V_STEPS; k++)
        printf("tick step %d %lu\n", k, (unsigned long)step_ticks[k]);
    for (k = 0; k < DW_V_LAWS; k++)
        printf("tick law %d %lu\n", k, (unsigned long)law_ticks[k]);
#endif
    return 0;
}
