/* The exact derivatives of g in C++ (derivatives.cpp): the C interface.
 *
 * plq_derivatives writes xdot = g(x, u) (2 nv) and [g_x, g_u] side by side in one
 * row-major (2 nv) x (2 nv + nu) array, with external wrenches given as in
 * plq_step (frame ids, 6 numbers each: force, moment, world axes [N, N m]).
 * Codes: PLQ_OK, PLQ_NOT_CONVERGED (the proximal iterations of constraintDynamics
 * stopped at max_iter), PLQ_ERROR, and PLQ_SINGULAR (an exact zero pivot in the
 * KKT matrix: F_x has lost rank); on any code but PLQ_OK the caller redoes the
 * evaluation in Python (ConstrainedDynamics._derivatives_fused). */
#pragma once

#include "api.h"

#ifdef __cplusplus
extern "C" {
#endif

/* cdef begin */
enum plq_derivatives_code { PLQ_SINGULAR = 3 };
int plq_derivatives(plq_core *core, const double *x, const double *u, int n_wrenches,
                    const int *wrench_frames, const double *wrenches, double *xdot,
                    double *jacobians);
/* cdef end */

#ifdef __cplusplus
}
#endif
