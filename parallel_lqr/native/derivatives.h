/* The exact derivatives of g in C++ (derivatives.cpp): the C interface.
 *
 * plq_derivatives writes xdot = g(x, u) (2 nv) and [g_x, g_u] side by side in one
 * row-major (2 nv) x (2 nv + nu) array, with external wrenches given as in
 * plq_step (frame ids, 6 numbers each: force, moment, world axes [N, N m]).
 * Codes: PLQ_OK, PLQ_NOT_CONVERGED (the proximal iterations of constraintDynamics
 * stopped at max_iter), PLQ_ERROR, and PLQ_SINGULAR (an exact zero pivot in the
 * KKT matrix: F_x has lost rank); on any code but PLQ_OK the caller redoes the
 * evaluation in Python (ConstrainedDynamics._derivatives_fused).
 *
 * plq_derivatives_along does the same at n knots without wrenches (xs: n states,
 * us: n actions, xdots and jacobians: n blocks of the sizes above, one after the
 * other), stopping at the first knot whose code is not PLQ_OK: it returns the number
 * of knots done (n when all are) and sets *code to the code of the knot it stopped
 * at (PLQ_OK when none). */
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
int plq_derivatives_along(plq_core *core, int n, const double *xs, const double *us,
                          double *xdots, double *jacobians, int *code);
/* cdef end */

#ifdef __cplusplus
}
#endif
