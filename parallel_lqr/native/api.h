/* The C interface of the native core (parallel_lqr/native).
 *
 * Python reads the declarations between the "cdef" markers of every header of
 * this folder (cffi ABI mode), so they must be plain C: no macros, no includes.
 * Arrays are C doubles in the package's conventions: x = (q, v) of size nq + nv,
 * u of size nu, placements as 12 numbers (rotation column-major, then translation).
 * Return codes: PLQ_OK (0), PLQ_NOT_CONVERGED (1: Pinocchio's proximal iterations
 * did not converge, the caller redoes the evaluation in Python), PLQ_ERROR (2). */
#pragma once
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* cdef begin */
enum plq_code { PLQ_OK = 0, PLQ_NOT_CONVERGED = 1, PLQ_ERROR = 2 };
typedef struct plq_core plq_core;

plq_core *plq_create(const char *model, size_t model_size, int n_closures, const int *sizes,
                     const int *joints, const double *placements, const int *frames, int n_rows,
                     const int *rows, int nu, const int *actuated, double absolute_accuracy,
                     double relative_accuracy, double mu, int max_iter, char *error,
                     size_t error_size);
void plq_destroy(plq_core *core);
int plq_nq(const plq_core *core);
int plq_nv(const plq_core *core);

int plq_g(plq_core *core, const double *x, const double *u, double *xdot);
int plq_step(plq_core *core, const double *x, const double *u, int n_wrenches,
             const int *wrench_frames, const double *wrenches, double h, int substeps,
             double *x_out, double *drift);
int plq_drift(plq_core *core, const double *x, double *drift);
/* cdef end */

#ifdef __cplusplus
}
#endif
