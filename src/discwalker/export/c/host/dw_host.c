/*
 * dw_host.c -- discwalker's side of an exported controller on the host (not
 * part of the exported library): the robot's sensors made from a simulated
 * state, the latency of the robot's bus, the robot end of the UDP link
 * (dw_udp.h), and the calls the tests and the benchmark make.  POSIX.
 *
 * dw_host_step and dw_host_sil_step have one signature, the one the sampled
 * loop calls (discwalker.export.inloop):
 *   int f(void *host, double t, const double *angles, uint32_t contact,
 *         double *torque, double *y)
 * angles: the joints' angles and the IMU's pitch [rad] (joint order);
 * torque: the motors' torques [N m] applied from this sample on; y: the
 * law's outputs at the sample whose torques are applied.
 * With the EKF (DW_EKF) `angles` are the sensor suite's readings, DW_HOST_NREAD
 * of them: the encoders' joint angles [rad], the gyro [rad/s], the
 * accelerometer's (forward, up) [m/s^2] and the tilt output [rad]; and y has
 * room for DW_NY + DW_NE + 1 values: the outputs, then this sample's estimate
 * (dw_ekf.h's xhat, its labels) and its label.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <stddef.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "dw_controller.h"
#include "dw_tables.h"
#include "dw_udp.h"

#define DW_LAT_MAX 16
#define DW_HOST_NREAD (DW_NJ + 4)
#define DW_HOST_STATS 14

typedef struct {
    dw_state s;
    int mode;                          /* 0: angles (dw_step_angles), 1: encoder counts (dw_step) */
    int latency;                       /* samples from a reading to its torques */
    int filled;                        /* the queue holds the first torques */
    double queue[DW_LAT_MAX + 1][DW_NU + DW_NY];
    uint32_t seq;
    int last_code;
    /* the UDP link */
    int fd;
    struct sockaddr_in peer;
    int timeout_us;
    int drop_every;                    /* tests: never send every k-th sensor packet */
    double pace;                       /* [s] send one packet per pace of wall time (0: lockstep) */
    double wall0;                      /* the wall clock at the first packet */
    double held[DW_NU + DW_NY];        /* the last answer (held when one is missing) */
    double stats[DW_HOST_STATS];       /* sent, answered, lost, late, bad, dropped, rtt sum, rtt
                                          max, then answers by round trip: < 50, 100, 200, 500,
                                          1000 us, longer */
} dw_host;

size_t dw_host_size(void) { return sizeof(dw_host); }
int dw_host_ekf(void) { return DW_EKF; }
size_t dw_host_state_offset(void) { return offsetof(dw_host, s); }
int dw_host_real_bytes(void) { return (int)sizeof(dw_real); }

void dw_host_init(dw_host *h, int mode, int latency, const double *dq0)
{
    dw_real d[DW_NQ];
    int i;
    memset(h, 0, sizeof *h);
    for (i = 0; i < DW_NQ; i++)
        d[i] = dq0 ? (dw_real)dq0[i] : DW_C(0.0);
    dw_init(&h->s, 0, d);
    h->mode = mode;
    h->latency = latency < 0 ? 0 : (latency > DW_LAT_MAX ? DW_LAT_MAX : latency);
    h->fd = -1;
}

/* the EKF's known start configuration (joint order) */
void dw_host_start_state(dw_host *h, const double *q0)
{
#if DW_EKF
    dw_real q[DW_NQ];
    int i;
    for (i = 0; i < DW_NQ; i++)
        q[i] = (dw_real)q0[i];
    dw_start_state(&h->s, q);
#else
    (void)h;
    (void)q0;
#endif
}

/* the encoders' readings of the joints' angles: the nearest count (with the
 * EKF `angles` are the DW_HOST_NREAD readings) */
void dw_host_sensors(double t, const double *angles, uint32_t contact, dw_sensors *in)
{
    int i;
    in->t = t;
    for (i = 0; i < DW_NJ; i++)
        in->counts[i] = dw_counts_zero[i] + (int32_t)lround(angles[i] * (double)dw_counts_per_rev[i] /
                                                            6.283185307179586);
#if DW_EKF
    in->gyro = (dw_real)angles[DW_NJ];
    in->acc[0] = (dw_real)angles[DW_NJ + 1];
    in->acc[1] = (dw_real)angles[DW_NJ + 2];
    in->imu_pitch = (dw_real)angles[DW_NJ + 3];
#else
    in->imu_pitch = (dw_real)angles[DW_NQ - 1];
    in->gyro = DW_C(0.0);
    in->acc[0] = in->acc[1] = DW_C(0.0);
#endif
    in->contact = contact;
}

/* the torques and outputs of the reading `latency` samples ago */
static void delay_line(dw_host *h, const double *now, double *torque, double *y)
{
    int i, k;
    if (!h->filled) {
        for (k = 0; k <= h->latency; k++)
            memcpy(h->queue[k], now, sizeof h->queue[k]);
        h->filled = 1;
    } else {
        for (k = 0; k < h->latency; k++)
            memcpy(h->queue[k], h->queue[k + 1], sizeof h->queue[k]);
        memcpy(h->queue[h->latency], now, sizeof h->queue[0]);
    }
    for (i = 0; i < DW_NU; i++)
        torque[i] = h->queue[0][i];
    if (y)
        for (i = 0; i < DW_NY; i++)
            y[i] = h->queue[0][DW_NU + i];
}

int dw_host_step(dw_host *h, double t, const double *angles, uint32_t contact, double *torque,
                 double *y)
{
    dw_real tau[DW_NU];
    double now[DW_NU + DW_NY];
    int i, code;
    if (h->mode == 1) {
        dw_sensors in;
        dw_host_sensors(t, angles, contact, &in);
        code = dw_step(&h->s, &in, tau);
    } else {
#if DW_EKF
        dw_readings r;
        for (i = 0; i < DW_NJ; i++)
            r.enc[i] = (dw_real)angles[i];
        r.gyro = (dw_real)angles[DW_NJ];
        r.acc[0] = (dw_real)angles[DW_NJ + 1];
        r.acc[1] = (dw_real)angles[DW_NJ + 2];
        r.tilt = (dw_real)angles[DW_NJ + 3];
        r.contact = contact;
        code = dw_step_readings(&h->s, t, &r, tau);
#else
        dw_real a[DW_NQ];
        for (i = 0; i < DW_NQ; i++)
            a[i] = (dw_real)angles[i];
        code = dw_step_angles(&h->s, t, a, contact, tau);
#endif
    }
    for (i = 0; i < DW_NU; i++)
        now[i] = (double)tau[i];
    for (i = 0; i < DW_NY; i++)
        now[DW_NU + i] = (double)h->s.y[i];
    delay_line(h, now, torque, y);
#if DW_EKF
    if (y) {
        for (i = 0; i < DW_NE; i++)
            y[DW_NY + i] = (double)h->s.ekf.xhat[i];
        y[DW_NY + DW_NE] = (double)h->s.ekf.label;
    }
#endif
    h->seq++;
    h->last_code = code;
    return code;
}

/* ---- the robot end of the UDP link ---------------------------------- */

int dw_host_sil_open(dw_host *h, int port, int timeout_us, int drop_every, double pace)
{
    h->pace = pace;
    h->fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (h->fd < 0)
        return -1;
    memset(&h->peer, 0, sizeof h->peer);
    h->peer.sin_family = AF_INET;
    h->peer.sin_port = htons((uint16_t)port);
    h->peer.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    h->timeout_us = timeout_us;
    h->drop_every = drop_every;
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* one sample over the link: send the readings, wait up to timeout_us for
 * the answer to this sample; a missing answer holds the last one (lost),
 * an answer to an earlier sample is dropped (late).  Never fails: a link
 * error counts as a lost answer. */
int dw_host_sil_step(dw_host *h, double t, const double *angles, uint32_t contact, double *torque,
                     double *y)
{
    unsigned char out[DW_SENSOR_BYTES], in[512];
    dw_sensors sensors;
    const uint32_t seq = h->seq++;
    double t0;
    int got = 0, code = h->last_code;
    if (h->pace > 0.0) { /* the control rate in wall time: wait for this sample's tick */
        struct timespec ts;
        double due;
        if (seq == 0)
            h->wall0 = now_s();
        due = h->wall0 + (double)seq * h->pace;
        ts.tv_sec = (time_t)due;
        ts.tv_nsec = (long)((due - (double)ts.tv_sec) * 1e9);
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    }
    t0 = now_s();
    dw_host_sensors(t, angles, contact, &sensors);
    dw_encode_sensors(out, seq, &sensors);
    if (h->drop_every > 0 && (seq + 1) % (uint32_t)h->drop_every == 0)
        h->stats[5] += 1; /* the test's lost sensor packet */
    else if (sendto(h->fd, out, sizeof out, 0, (struct sockaddr *)&h->peer, sizeof h->peer) ==
             (long)sizeof out)
        h->stats[0] += 1;
    for (;;) {
        const double left = (double)h->timeout_us * 1e-6 - (now_s() - t0);
        struct pollfd p;
        uint32_t rseq;
        int rcode, i;
        double tau[DW_NU];
        long len;
        if (left <= 0.0)
            break;
        p.fd = h->fd;
        p.events = POLLIN;
        if (poll(&p, 1, (int)ceil(left * 1e3)) <= 0)
            break;
        len = (long)recv(h->fd, in, sizeof in, 0);
        if (len < 0)
            break;
        if (dw_decode_torques(in, len, &rseq, &rcode, tau) != 0) {
            h->stats[4] += 1;
            continue;
        }
        if (rseq != seq) {
            h->stats[3] += 1; /* an earlier sample's answer, too late */
            continue;
        }
        for (i = 0; i < DW_NU; i++)
            h->held[i] = tau[i];
        code = rcode;
        got = 1;
        break;
    }
    if (got) {
        const double rtt = now_s() - t0;
        h->stats[1] += 1;
        h->stats[6] += rtt;
        if (rtt > h->stats[7])
            h->stats[7] = rtt;
        h->stats[rtt < 50e-6 ? 8 : rtt < 100e-6 ? 9 : rtt < 200e-6 ? 10 : rtt < 500e-6 ? 11
                 : rtt < 1e-3 ? 12 : 13] += 1;
    } else {
        h->stats[2] += 1;
    }
    h->last_code = code;
    delay_line(h, h->held, torque, y);
    return code;
}

void dw_host_sil_close(dw_host *h)
{
    unsigned char b[8];
    if (h->fd < 0)
        return;
    dw_put32(b, DW_STOP_MAGIC);
    dw_put32(b + 4, h->seq);
    sendto(h->fd, b, sizeof b, 0, (struct sockaddr *)&h->peer, sizeof h->peer);
    close(h->fd);
    h->fd = -1;
}

void dw_host_stats(const dw_host *h, double out[DW_HOST_STATS])
{
    memcpy(out, h->stats, sizeof h->stats);
}

/* ---- the law alone (the tests' seeded states) ------------------------ */

int dw_host_law(double t, double t_start, double sigma_offset, const double *q, const double *dq,
                double *u, double *y)
{
    dw_state s;
    dw_real qq[DW_NQ], dd[DW_NQ], uu[DW_NU], yy[DW_NY];
    int i, code;
    dw_init(&s, 0, NULL);
    s.t_start = t_start;
    s.sigma_offset = (dw_real)sigma_offset;
    for (i = 0; i < DW_NQ; i++) {
        qq[i] = (dw_real)q[i];
        dd[i] = (dw_real)dq[i];
    }
    code = dw_law(&s, t, qq, dd, uu, yy);
    for (i = 0; i < DW_NU; i++)
        u[i] = (double)uu[i];
    for (i = 0; i < DW_NY; i++)
        y[i] = (double)yy[i];
    return code;
}

/* many states: codes[k], u[k * DW_NU ...] */
void dw_host_law_many(int n, const double *t, double t_start, double sigma_offset, const double *q,
                      const double *dq, int *codes, double *u, double *y)
{
    int k;
    for (k = 0; k < n; k++)
        codes[k] = dw_host_law(t[k], t_start, sigma_offset, q + k * DW_NQ, dq + k * DW_NQ,
                               u + k * DW_NU, y + k * DW_NY);
}

/* the constrained law's stage alone on many inputs (double arrays, the
 * layouts of dw_envelope_apply); bits[k] its return (-1: a plain export) */
void dw_host_envelope_many(int n, const double *q, const double *dq, const double *D,
                           const double *dh, double *ddq, double *u, int *bits)
{
    int k, i;
    for (k = 0; k < n; k++) {
#if DW_CONSTRAINED
        dw_real qq[DW_NQ], dd[DW_NQ], DD[DW_NQ * DW_NQ], hh[DW_NR + 1], aa[DW_NQ], uu[DW_NU];
        for (i = 0; i < DW_NQ; i++) {
            qq[i] = (dw_real)q[k * DW_NQ + i];
            dd[i] = (dw_real)dq[k * DW_NQ + i];
            aa[i] = (dw_real)ddq[k * DW_NQ + i];
        }
        for (i = 0; i < DW_NQ * DW_NQ; i++)
            DD[i] = (dw_real)D[k * DW_NQ * DW_NQ + i];
        for (i = 0; i < DW_NR + 1; i++)
            hh[i] = (dw_real)dh[k * (DW_NR + 1) + i];
        for (i = 0; i < DW_NU; i++)
            uu[i] = (dw_real)u[k * DW_NU + i];
        bits[k] = dw_envelope_apply(qq, dd, DD, 0u, hh, aa, uu);
        for (i = 0; i < DW_NQ; i++)
            ddq[k * DW_NQ + i] = (double)aa[i];
        for (i = 0; i < DW_NU; i++)
            u[k * DW_NU + i] = (double)uu[i];
#else
        (void)q, (void)dq, (void)D, (void)dh, (void)ddq, (void)u, (void)i;
        bits[k] = -1;
#endif
    }
}

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* [ns] per dw_law call over `reps` passes of the n states (the benchmark),
 * in the calling thread's CPU time (a shared machine's waits excluded) */
double dw_host_bench_law(int n, const double *q, const double *dq, int reps)
{
    dw_state s;
    dw_real qq[64][DW_NQ], dd[64][DW_NQ], u[DW_NU], y[DW_NY];
    volatile dw_real sink = DW_C(0.0);
    double t0, t1;
    int i, k, r;
    if (n > 64)
        n = 64;
    dw_init(&s, 0, NULL);
    for (k = 0; k < n; k++)
        for (i = 0; i < DW_NQ; i++) {
            qq[k][i] = (dw_real)q[k * DW_NQ + i];
            dd[k][i] = (dw_real)dq[k * DW_NQ + i];
        }
    t0 = cpu_s();
    for (r = 0; r < reps; r++)
        for (k = 0; k < n; k++) {
            dw_law(&s, 0.0, qq[k], dd[k], u, y);
            sink += u[0];
        }
    t1 = cpu_s();
    (void)sink;
    return (t1 - t0) * 1e9 / ((double)reps * (double)n);
}

#ifdef DW_FLOAT
/* the float build's dw_sinf (0), dw_cosf (1), dw_expf (2) on x[0..n) */
void dw_host_mathf(int which, int n, const float *x, float *y)
{
    int k;
    for (k = 0; k < n; k++)
        y[k] = which == 0 ? DW_SIN(x[k]) : (which == 1 ? DW_COS(x[k]) : DW_EXP(x[k]));
}
#endif
