/*
 * dw_udp.h -- the software-in-the-loop packets (discwalker.export.sil): the
 * robot (or its simulator) sends one sensor packet per sample, the controller
 * answers with one torque packet.  Every field little-endian, floats IEEE 754
 * binary64; the byte offsets below are the format.
 *
 * sensor packet (robot -> controller), DW_SENSOR_BYTES bytes:
 *   0   uint32  magic DW_SENSOR_MAGIC ("DWS1")
 *   4   uint32  seq: the sample's number (0, 1, 2, ...)
 *   8   float64 t [s]: the sample's time
 *   16  uint32  contact: bit 0 foot A's switch closed, bit 1 foot B's
 *   20  uint32  n: the number of encoders (DW_NJ)
 *   24  int32   counts[DW_NJ]: encoder counts (dw_controller.h)
 *   24+4*DW_NJ  float64 imu_pitch [rad] (with the EKF: the tilt output)
 *   32+4*DW_NJ  float64 gyro [rad/s]            } exported with the EKF
 *   40+4*DW_NJ  float64 acc[2] [m/s^2]          } (DW_EKF) only
 * torque packet (controller -> robot), DW_TORQUE_BYTES bytes:
 *   0   uint32  magic DW_TORQUE_MAGIC ("DWT1")
 *   4   uint32  seq: the sensor packet's it answers
 *   8   int32   code: dw_step's return code (DW_OK = 0)
 *   12  uint32  n: the number of motors (DW_NU)
 *   16  float64 torque[DW_NU] [N m]
 * stop packet (robot -> controller): uint32 DW_STOP_MAGIC ("DWQ1"), uint32 seq.
 */
#ifndef DW_UDP_H
#define DW_UDP_H

#include <stdint.h>
#include <string.h>

#include "dw_controller.h"

#define DW_SENSOR_MAGIC 0x31535744u /* "DWS1" */
#define DW_TORQUE_MAGIC 0x31545744u /* "DWT1" */
#define DW_STOP_MAGIC 0x31515744u   /* "DWQ1" */
#define DW_SENSOR_BYTES (24 + 4 * DW_NJ + 8 + 24 * DW_EKF)
#define DW_TORQUE_BYTES (16 + 8 * DW_NU)

static inline void dw_put32(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)v;
    b[1] = (unsigned char)(v >> 8);
    b[2] = (unsigned char)(v >> 16);
    b[3] = (unsigned char)(v >> 24);
}

static inline uint32_t dw_get32(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static inline void dw_put64f(unsigned char *b, double x)
{
    uint64_t v;
    memcpy(&v, &x, 8);
    dw_put32(b, (uint32_t)v);
    dw_put32(b + 4, (uint32_t)(v >> 32));
}

static inline double dw_get64f(const unsigned char *b)
{
    uint64_t v = (uint64_t)dw_get32(b) | (uint64_t)dw_get32(b + 4) << 32;
    double x;
    memcpy(&x, &v, 8);
    return x;
}

static inline void dw_encode_sensors(unsigned char b[DW_SENSOR_BYTES], uint32_t seq, const dw_sensors *in)
{
    int i;
    dw_put32(b, DW_SENSOR_MAGIC);
    dw_put32(b + 4, seq);
    dw_put64f(b + 8, in->t);
    dw_put32(b + 16, in->contact);
    dw_put32(b + 20, DW_NJ);
    for (i = 0; i < DW_NJ; i++)
        dw_put32(b + 24 + 4 * i, (uint32_t)in->counts[i]);
    dw_put64f(b + 24 + 4 * DW_NJ, (double)in->imu_pitch);
#if DW_EKF
    dw_put64f(b + 32 + 4 * DW_NJ, (double)in->gyro);
    dw_put64f(b + 40 + 4 * DW_NJ, (double)in->acc[0]);
    dw_put64f(b + 48 + 4 * DW_NJ, (double)in->acc[1]);
#endif
}

/* 0: a sensor packet of this robot; -1: anything else */
static inline int dw_decode_sensors(const unsigned char *b, long len, uint32_t *seq, dw_sensors *in)
{
    int i;
    if (len != DW_SENSOR_BYTES || dw_get32(b) != DW_SENSOR_MAGIC || dw_get32(b + 20) != DW_NJ)
        return -1;
    *seq = dw_get32(b + 4);
    in->t = dw_get64f(b + 8);
    in->contact = dw_get32(b + 16);
    for (i = 0; i < DW_NJ; i++)
        in->counts[i] = (int32_t)dw_get32(b + 24 + 4 * i);
    in->imu_pitch = (dw_real)dw_get64f(b + 24 + 4 * DW_NJ);
#if DW_EKF
    in->gyro = (dw_real)dw_get64f(b + 32 + 4 * DW_NJ);
    in->acc[0] = (dw_real)dw_get64f(b + 40 + 4 * DW_NJ);
    in->acc[1] = (dw_real)dw_get64f(b + 48 + 4 * DW_NJ);
#else
    in->gyro = DW_C(0.0);
    in->acc[0] = in->acc[1] = DW_C(0.0);
#endif
    return 0;
}

static inline void dw_encode_torques(unsigned char b[DW_TORQUE_BYTES], uint32_t seq, int code,
                              const dw_real torque[DW_NU])
{
    int i;
    dw_put32(b, DW_TORQUE_MAGIC);
    dw_put32(b + 4, seq);
    dw_put32(b + 8, (uint32_t)code);
    dw_put32(b + 12, DW_NU);
    for (i = 0; i < DW_NU; i++)
        dw_put64f(b + 16 + 8 * i, (double)torque[i]);
}

/* 0: a torque packet of this robot; -1: anything else */
static inline int dw_decode_torques(const unsigned char *b, long len, uint32_t *seq, int *code,
                             double torque[DW_NU])
{
    int i;
    if (len != DW_TORQUE_BYTES || dw_get32(b) != DW_TORQUE_MAGIC || dw_get32(b + 12) != DW_NU)
        return -1;
    *seq = dw_get32(b + 4);
    *code = (int)(int32_t)dw_get32(b + 8);
    for (i = 0; i < DW_NU; i++)
        torque[i] = dw_get64f(b + 16 + 8 * i);
    return 0;
}

#endif
