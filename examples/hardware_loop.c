/* hardware_loop.c: a 1 kHz hardware-loop skeleton around a law exported by
 * `parallel-lqr export ROBOT --c DIR`.
 *
 * Build (DIR holds plqr_law.h and plqr_law.c):
 *   cc -std=c99 -O2 -Wall -Werror -I DIR hardware_loop.c DIR/plqr_law.c -o hardware_loop -lm
 *
 * Here the "hardware" is a pipe, so that a simulated plant can drive the loop: each
 * period the plant writes one frame of 1 + PLQR_NX doubles (the time [s], then the
 * state x = (q, v) read from the encoders) on standard input, and reads PLQR_NU
 * doubles (the torques [N m]) from standard output.  The loop ends when the input
 * ends.  On a robot, replace read_encoders() and write_torques() by the drivers and
 * build with -DPLQR_LOOP_REALTIME: the loop then also waits for its next 1 ms period
 * with clock_nanosleep(TIMER_ABSTIME) (run it in a SCHED_FIFO thread with locked
 * memory; plqr_control allocates nothing and holds no state, so it is safe there).
 */
#define _POSIX_C_SOURCE 200112L
#include <stdio.h>
#include <time.h>

#include "plqr_law.h"

#define PERIOD_NS 1000000L /* 1 kHz */

/* --8<-- [start:io] */
/* One encoder frame: t [s] and x = (q [rad], v [rad/s]) in the law's joint order.
 * Returns 0 when there is nothing more to read. */
static int read_encoders(double *t, double *x)
{
    double frame[1 + PLQR_NX];
    int i;
    if (fread(frame, sizeof frame, 1, stdin) != 1) return 0;
    *t = frame[0];
    for (i = 0; i < PLQR_NX; ++i) x[i] = frame[1 + i];
    return 1;
}

/* One torque command u [N m], in the law's actuated order. */
static int write_torques(const double *u)
{
    if (fwrite(u, sizeof(double), PLQR_NU, stdout) != PLQR_NU) return 0;
    return fflush(stdout) == 0;
}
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
    double t, x[PLQR_NX], u[PLQR_NU] = {0.0};
    long periods = 0, refused = 0, off_schedule = 0;
#ifdef PLQR_LOOP_REALTIME
    struct timespec next;
    clock_gettime(CLOCK_MONOTONIC, &next);
#endif
    while (read_encoders(&t, x)) {
        /* With an exported estimator (output feedback, encoders on the actuated
         * joints only), x would come from plqr_estimator_update(t, y, x) here. */
        int code = plqr_control(t, x, u);
        if (code == PLQR_NOT_FINITE) {
            /* u was not written: the previous command stays; a real driver would
             * count these and go to its safe state after a few in a row. */
            ++refused;
        } else if (code != PLQR_OK) {
            ++off_schedule; /* before or after the schedule: the end knot is held */
        }
        if (!write_torques(u)) return 1;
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
