/* hardware_loop.c: a 1 kHz hardware-loop skeleton around an export of
 * `parallel-lqr export ROBOT --c DIR --sensors actuated`: read the encoders, run the
 * estimator, run the law, write the torques.
 *
 * Build (DIR holds plqr_law.[ch] and plqr_estimator.[ch]):
 *   cc -std=c99 -O2 -Wall -Werror -I DIR hardware_loop.c DIR/plqr_law.c \
 *      DIR/plqr_estimator.c -o hardware_loop -lm
 * With every joint's angle and velocity measured there is no estimator: export the
 * law alone (no --sensors) and build with -DPLQR_LOOP_FULL_STATE, without
 * plqr_estimator.c.
 *
 * Here the "hardware" is a pipe, so that a simulated plant can drive the loop.  Each
 * period the plant writes one frame on standard input and reads one on standard
 * output (doubles, native byte order); the loop ends when the input ends.
 *   Output feedback, in:  t [s], the reading y (PLQR_EST_NY: the encoders [rad]),
 *                         then the torque the drivers applied over the last period
 *                         (PLQR_NU [N m], after their saturation; ignored at first);
 *                   out:  the torques u (PLQR_NU [N m]), then the estimate the law
 *                         acted on (PLQR_NX, telemetry).
 *   Full state,     in:   t [s], x = (q [rad], v [rad/s]) (PLQR_NX);
 *                   out:  u (PLQR_NU [N m]).
 * On a robot, replace read_sensors() and write_outputs() by the drivers and build
 * with -DPLQR_LOOP_REALTIME: the loop then also waits for its next 1 ms period with
 * clock_nanosleep(TIMER_ABSTIME) (run it in a SCHED_FIFO thread with locked memory;
 * plqr_control and plqr_estimator_update allocate nothing and hold no state of
 * their own: the filter's state is the buffer x_hat below).
 */
#define _POSIX_C_SOURCE 200112L
#include <stdio.h>
#include <time.h>

#include "plqr_law.h"
#ifndef PLQR_LOOP_FULL_STATE
#include "plqr_estimator.h"
#endif

#define PERIOD_NS 1000000L /* 1 kHz */

/* --8<-- [start:io] */
#ifndef PLQR_LOOP_FULL_STATE
/* One sample: t [s], the encoders y and the torque applied over the last period.
 * Returns 0 when there is nothing more to read. */
static int read_sensors(double *t, double *y, double *u_applied)
{
    double frame[1 + PLQR_EST_NY + PLQR_NU];
    int i;
    if (fread(frame, sizeof frame, 1, stdin) != 1) return 0;
    *t = frame[0];
    for (i = 0; i < PLQR_EST_NY; ++i) y[i] = frame[1 + i];
    for (i = 0; i < PLQR_NU; ++i) u_applied[i] = frame[1 + PLQR_EST_NY + i];
    return 1;
}

/* The torque command u [N m] in the law's actuated order, and the estimate (telemetry). */
static int write_outputs(const double *u, const double *x_hat)
{
    if (fwrite(u, sizeof(double), PLQR_NU, stdout) != PLQR_NU) return 0;
    if (fwrite(x_hat, sizeof(double), PLQR_NX, stdout) != PLQR_NX) return 0;
    return fflush(stdout) == 0;
}
#else
/* One frame: t [s] and x = (q [rad], v [rad/s]) in the law's joint order. */
static int read_sensors(double *t, double *x)
{
    double frame[1 + PLQR_NX];
    int i;
    if (fread(frame, sizeof frame, 1, stdin) != 1) return 0;
    *t = frame[0];
    for (i = 0; i < PLQR_NX; ++i) x[i] = frame[1 + i];
    return 1;
}

static int write_outputs(const double *u)
{
    if (fwrite(u, sizeof(double), PLQR_NU, stdout) != PLQR_NU) return 0;
    return fflush(stdout) == 0;
}
#endif
/* --8<-- [end:io] */

#ifdef PLQR_LOOP_REALTIME
static void wait_next_period(struct timespec *next)
{
    next->tv_nsec += PERIOD_NS;
    while (next->tv_nsec >= 1000000000L) {
        next->tv_nsec -= 1000000000L;
        next->tv_sec += 1;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, next, NULL);
}
#endif

/* --8<-- [start:loop] */
int main(void)
{
    double t, u[PLQR_NU] = {0.0};
    long periods = 0, refused = 0, off_schedule = 0;
#ifndef PLQR_LOOP_FULL_STATE
    /* the estimate x^ (what the law reads), then the filter's own state: one buffer,
     * in this program's memory, untouched between calls */
    double x_hat[PLQR_EST_NSTATE], y[PLQR_EST_NY], u_applied[PLQR_NU];
    double *x = x_hat;
#else
    double x[PLQR_NX];
#endif
#ifdef PLQR_LOOP_REALTIME
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
#endif
#ifndef PLQR_LOOP_FULL_STATE
    while (read_sensors(&t, y, u_applied)) {
        int code;
        if (periods == 0) /* the robot starts at rest at the reference's first state */
            plqr_estimator_reset(t, plqr_estimator_start, x_hat);
        /* predict with the torque the drivers applied (saturation included), correct
         * with the encoders; NULL at the first sample: nothing was applied yet */
        if (plqr_estimator_update(t, y, periods == 0 ? NULL : u_applied, x_hat) ==
            PLQR_EST_NOT_FINITE)
            ++refused; /* x_hat unchanged: the law acts on the last estimate */
        code = plqr_control(t, x, u);
#else
    while (read_sensors(&t, x)) {
        int code = plqr_control(t, x, u);
#endif
        if (code == PLQR_NOT_FINITE) {
            /* u was not written: the previous command stays; a real driver would
             * count these and go to its safe state after a few in a row. */
            ++refused;
        } else if (code != PLQR_OK) {
            ++off_schedule; /* before or after the schedule: the end knot is held */
        }
#ifndef PLQR_LOOP_FULL_STATE
        if (!write_outputs(u, x_hat)) return 1;
#else
        if (!write_outputs(u)) return 1;
#endif
        ++periods;
#ifdef PLQR_LOOP_REALTIME
        wait_next_period(&next);
#endif
    }
    fprintf(stderr, "hardware_loop: %s, %ld periods, %ld refused inputs, %ld off schedule\n",
            PLQR_ROBOT_NAME, periods, refused, off_schedule);
    return 0;
}
/* --8<-- [end:loop] */
