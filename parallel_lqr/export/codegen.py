"""C99 code generation for an :class:`~parallel_lqr.export.law.ExportedLaw`.

The generated pair (``<prefix>_law.h``, ``<prefix>_law.c``) depends on ``<math.h>``
alone.  Every number is written with Python's shortest round-trip ``repr``, so the C
compiler reads back exactly the double the Python law holds.  The C function repeats
the Python law's arithmetic operation for operation:

* knot location as :meth:`~parallel_lqr.trajectory.Trajectory.locate` (one division
  on uniform knots, else the search of ``numpy.searchsorted(side="right") - 1``),
  the last (first) knot held after (before) the schedule;
* ``x0 = s[k] + w * (s[k+1] - s[k])``, the same for u0 and the gain entries;
* ``u = u0 - G (x ⊖ x0)``, the difference taken joint by joint
  (:func:`difference_code`), the product summed in index order as the Python laws
  sum it (:func:`parallel_lqr.linalg.index_order`).

On revolute and prismatic joints the C law and the Python law give the same bits;
the C quaternion difference of a spherical joint may differ from Pinocchio's by an ulp.
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Iterable

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.export.law import SPHERICAL, VECTOR, ExportedLaw, JointSegment
from parallel_lqr.lqr import FAST_POLE_FRACTION

OK, BEFORE_START, AFTER_END, NOT_FINITE = 0, 1, 2, 3
"""Return codes of ``plqr_control`` (also #defined in the header)."""

_PREFIX = re.compile(r"[a-z][a-z0-9_]{0,30}")


def _num(value: float) -> str:
    value = float(value)
    if not math.isfinite(value):
        raise ExportError(f"cannot export a non-finite number ({value!r}) into C")
    text = repr(value)
    return text if any(c in text for c in ".en") else text + ".0"


def _array(values: np.ndarray, indent: str = "    ") -> str:
    """A C initializer for a (nested) array, innermost rows on one line."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 1:
        return "{" + ", ".join(_num(v) for v in arr) + "}"
    inner = [_array(a, indent + "    ") for a in arr]
    return "{\n" + ",\n".join(indent + row for row in inner) + "\n" + indent[:-4] + "}"


def _comment_safe(text: str) -> str:
    return text.replace("*/", "* /")


def state_labels(law: ExportedLaw) -> tuple[list[str], list[str]]:
    """Names and units of the entries of x = (q, v), in order."""
    names, units = [""] * law.nx, [""] * law.nx
    for seg in law.segments:
        if seg.kind == SPHERICAL:
            q_parts, v_parts = ["x", "y", "z", "w"], ["x", "y", "z"]
        else:
            q_parts, v_parts = [""], [""]
        for i, part in enumerate(q_parts):
            names[seg.idx_q + i] = f"q:{seg.name}" + (f":{part}" if part else "")
            units[seg.idx_q + i] = "1" if seg.kind != VECTOR else seg.unit_q
        for i, part in enumerate(v_parts):
            names[law.nq + seg.idx_v + i] = f"v:{seg.name}" + (f":{part}" if part else "")
            units[law.nq + seg.idx_v + i] = seg.unit_v
    return names, units


def difference_code(segments: Iterable[JointSegment], nq: int, nv: int, p: str) -> str:
    """Body of ``static void {p}_difference(x, x0, dx)``: dx = x ⊖ x0 (length 2 nv).

    Each joint kind maps to its own code: a subtraction for revolute and prismatic
    joints (consecutive ones share a loop) and log3(conj(q0) q1) for a spherical
    joint, as Pinocchio's ``difference`` computes them.  Velocities always subtract.
    """
    lines: list[str] = []
    run: list[JointSegment] = []

    def flush() -> None:
        if not run:
            return
        q_first, v_first = run[0].idx_q, run[0].idx_v
        n = len(run)
        names = ", ".join(s.name for s in run)
        lines.append(f"    /* {names}: q - q0 */")
        if q_first == v_first:
            lines.append(f"    for (i = {q_first}; i < {q_first + n}; ++i) dx[i] = x[i] - x0[i];")
        else:
            lines.append(
                f"    for (i = 0; i < {n}; ++i) "
                f"dx[{v_first} + i] = x[{q_first} + i] - x0[{q_first} + i];"
            )
        run.clear()

    for seg in segments:
        if seg.kind == VECTOR:
            if run and (seg.idx_q != run[-1].idx_q + 1 or seg.idx_v != run[-1].idx_v + 1):
                flush()
            run.append(seg)
            continue
        flush()
        if seg.kind == SPHERICAL:
            lines.append(f"    /* {seg.name}: spherical, log3(conj(q0) q) in the joint frame */")
            lines.append(
                f"    {p}_quaternion_difference(x0 + {seg.idx_q}, x + {seg.idx_q}, "
                f"dx + {seg.idx_v});"
            )
        else:  # pragma: no cover - joint_segments refuses other kinds
            raise ExportError(f"no C difference code for joint kind {seg.kind!r}")
    flush()
    lines.append("    /* velocities: v - v0 */")
    lines.append(f"    for (i = 0; i < {nv}; ++i) dx[{nv} + i] = x[{nq} + i] - x0[{nq} + i];")
    return "\n".join(lines)


def interpolate_code(segments: Iterable[JointSegment], nq: int, nv: int, p: str) -> str:
    """Body of ``static void {p}_interpolate(a, b, w, x0)``: the state a fraction w of the
    way from knot a to knot b, as the robot's ``state_interpolate`` (Pinocchio's
    ``interpolate``: a + w (b - a) on vector coordinates, the geodesic
    q0 (+) w (q1 (-) q0) on Lie groups; velocities linear)."""
    lines: list[str] = []
    for seg in segments:
        q = seg.idx_q
        if seg.kind == VECTOR:
            lines.append(f"    x0[{q}] = a[{q}] + w * (b[{q}] - a[{q}]); /* {seg.name} */")
        elif seg.kind == SPHERICAL:
            lines.append(
                f"    {p}_quaternion_interpolate(a + {q}, b + {q}, w, x0 + {q}); /* {seg.name} */"
            )
        else:  # pragma: no cover - joint_segments refuses other kinds
            raise ExportError(f"no C interpolation code for joint kind {seg.kind!r}")
    lines.append("    /* velocities: v0 + w (v1 - v0) */")
    lines.append(f"    for (i = {nq}; i < {nq + nv}; ++i) x0[i] = a[i] + w * (b[i] - a[i]);")
    return "\n".join(lines)


_QUAT = """
/* Pinocchio's SO(3) difference on unit quaternions stored (x, y, z, w):
 * d = log3(conj(a) * b), the rotation vector of R(a)^T R(b), angle in [0, pi]. */
static void {p}_quaternion_difference(const double *a, const double *b, double *d)
{{
    double px = a[3] * b[0] - b[3] * a[0] - (a[1] * b[2] - a[2] * b[1]);
    double py = a[3] * b[1] - b[3] * a[1] - (a[2] * b[0] - a[0] * b[2]);
    double pz = a[3] * b[2] - b[3] * a[2] - (a[0] * b[1] - a[1] * b[0]);
    double pw = a[3] * b[3] + a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double n, s;
    if (pw < 0.0) {{ /* the same rotation, taken the short way */
        px = -px; py = -py; pz = -pz; pw = -pw;
    }}
    n = sqrt(px * px + py * py + pz * pz);
    s = n > 0.0 ? 2.0 * atan2(n, pw) / n : 2.0 / pw;
    d[0] = s * px;
    d[1] = s * py;
    d[2] = s * pz;
}}
"""

_QUAT_INTERPOLATE = """
/* Pinocchio's SO(3) interpolation: a (+) w (b (-) a) = a * exp3(w log3(conj(a) b)),
 * integrated as {p}_quaternion_integrate does. */
static void {p}_quaternion_interpolate(const double *a, const double *b, double w, double *out)
{{
    double d[3];
    {p}_quaternion_difference(a, b, d);
    d[0] *= w;
    d[1] *= w;
    d[2] *= w;
    {p}_quaternion_integrate(a, d, out);
}}
"""


_QUAT_INTEGRATE = """
/* Pinocchio's SO(3) integration on unit quaternions stored (x, y, z, w):
 * out = a * exp3(d), then its first-order renormalisation of the product. */
static void {p}_quaternion_integrate(const double *a, const double *d, double *out)
{{
    double n, s, ex, ey, ez, ew, k;
    n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    s = n > 0.0 ? sin(0.5 * n) / n : 0.5;
    ex = s * d[0];
    ey = s * d[1];
    ez = s * d[2];
    ew = cos(0.5 * n);
    out[0] = a[3] * ex + ew * a[0] + (a[1] * ez - a[2] * ey);
    out[1] = a[3] * ey + ew * a[1] + (a[2] * ex - a[0] * ez);
    out[2] = a[3] * ez + ew * a[2] + (a[0] * ey - a[1] * ex);
    out[3] = a[3] * ew - (a[0] * ex + a[1] * ey + a[2] * ez);
    k = 0.5 * (3.0 - (out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]));
    out[0] *= k;
    out[1] *= k;
    out[2] *= k;
    out[3] *= k;
}}
"""


def integrate_code(segments: Iterable[JointSegment], nq: int, nv: int, p: str) -> str:
    """Body of ``static void {p}_integrate(a, d, x)``: x = a ⊕ d (d of length 2 nv), as
    Pinocchio's ``integrate``: a sum on vector coordinates and velocities,
    a ⊗ exp3(d) renormalised to first order on a spherical joint."""
    lines: list[str] = []
    for seg in segments:
        q, v = seg.idx_q, seg.idx_v
        if seg.kind == VECTOR:
            lines.append(f"    x[{q}] = a[{q}] + d[{v}]; /* {seg.name} */")
        elif seg.kind == SPHERICAL:
            lines.append(
                f"    {p}_quaternion_integrate(a + {q}, d + {v}, x + {q}); /* {seg.name} */"
            )
        else:  # pragma: no cover - joint_segments refuses other kinds
            raise ExportError(f"no C integration code for joint kind {seg.kind!r}")
    lines.append("    /* velocities: v0 + dv */")
    lines.append(f"    for (i = 0; i < {nv}; ++i) x[{nq} + i] = a[{nq} + i] + d[{nv} + i];")
    return "\n".join(lines)


def design_text(law: ExportedLaw) -> list[str]:
    """How the gains were designed, as header lines: continuous or discrete, at which rate
    and, for a trajectory law designed for a rate, why (the rule of
    :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR`)."""
    if law.rate is None:
        return ["Continuous-time design."]
    if law.kind == "fixed_point":
        return [f"Discrete-time design at {law.rate:g} Hz (zero-order hold)."]
    pole = "the continuous design's fastest closed-loop pole"
    pole += "" if law.fastest_pole is None else f", {law.fastest_pole:.4g} rad/s,"
    limit = f"{FAST_POLE_FRACTION:g} x rate = {FAST_POLE_FRACTION * law.rate:g} rad/s"
    if not law.discrete:
        text = f"Continuous-time design, kept for a controller at {law.rate:g} Hz: {pole} is "
        text += f"within {limit}."
    else:
        hold = f"knots every {np.diff(law.times)[0] * 1e3:g} ms" if law.uniform else "uneven knots"
        text = f"Discrete-time design for a controller at {law.rate:g} Hz: {pole} exceeds "
        text += f"{limit}, so the gains are the discrete-time design with the action held "
        text += f"over each knot interval (zero-order hold, {hold})."
    return textwrap.wrap(text, 84)


def _header(law: ExportedLaw, p: str) -> str:
    P = p.upper()
    names, units = state_labels(law)
    kind = "fixed-point" if law.kind == "fixed_point" else "trajectory"
    eq = "Eq. (25)" if law.kind == "fixed_point" else "Eq. (35)"
    out = [
        f"/* {p}_law.h: {kind} tangent-space LQR of the robot {law.robot_name!r}, {eq}.",
        " *",
        " * Generated by parallel_lqr (parallel-lqr export --c); do not edit, export again.",
    ]
    out += [f" * {line}" for line in design_text(law)]
    out += [f" * {_comment_safe(line)}" for line in law.info]
    out += [
        " *",
        f" * State x = (q, v), {P}_NX = {law.nx} entries, in the package's joint order:",
    ]
    out += [
        f" *   x[{i:>3}]  {n:<28} [{u}]" for i, (n, u) in enumerate(zip(names, units, strict=True))
    ]
    out += [f" * Action u, {P}_NU = {law.nu} entries, in the actuated order:"]
    out += [
        f" *   u[{i:>3}]  {n:<28} [{u}]"
        for i, (n, u) in enumerate(zip(law.actuated_names, law.actuated_units, strict=True))
    ]
    out += [
        " *",
        " * Law:",
    ]
    if law.kind == "fixed_point":
        out += [
            " *   u = u0 - G (x (-) x0), with x0 the held state, u0 its holding action",
            " *   (preload included) and G = K~ U^T the full-state gain (nu x 2 nv).",
        ]
    else:
        out += [
            f" *   u = u0(t) - G(t) (x (-) x0(t)) on {law.n_knots} knots from "
            f"t = {law.times[0]:g} s to {law.times[-1]:g} s;",
            " *   x0, u0 and the gain G = K~ U^T are linear between knots, and held at",
            " *   the first (last) knot before (after) the schedule.",
        ]
    out += [
        " *   x (-) x0 is the tangent-space difference: q - q0 for revolute and prismatic",
        " *   joints, Pinocchio's Lie-group difference for the others; v - v0.",
        " *",
        f" * int {p}_control(double t, const double *x, double *u);",
        " *   t  time [s] (read by a trajectory law; a fixed-point law ignores it),",
        f" *   x  the measured state, {P}_NX doubles as listed above,",
        f" *   u  output, {P}_NU doubles [N m or N].",
        " *   Returns",
        f" *     {P}_OK ({OK})            u written;",
        f" *     {P}_BEFORE_START ({BEFORE_START})  t before the first knot: u written, "
        "first knot held;",
        f" *     {P}_AFTER_END ({AFTER_END})     t after the last knot: u written, last knot held;",
        f" *     {P}_NOT_FINITE ({NOT_FINITE})    t (trajectory law) or an entry of x is NaN or",
        " *                         infinite: u is NOT written (keep the previous command",
        " *                         or go to a safe state).",
        " *   No allocation, no static mutable state, no I/O: reentrant and safe to call",
        " *   from a real-time thread.  Compile as C99 (cc -std=c99 -O2; link with -lm).",
        " *   With floating-point contraction off (the default for -std=c99 in GCC; do not",
        " *   build with -ffp-contract=fast), the result equals the Python law's bit for",
        " *   bit on revolute and prismatic joints (to an ulp on spherical ones).",
        " */",
        f"#ifndef {P}_LAW_H",
        f"#define {P}_LAW_H",
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
        f'#define {P}_ROBOT_NAME "{law.robot_name}"',
        f'#define {P}_LAW_KIND "{law.kind}"',
        f"#define {P}_NQ {law.nq}",
        f"#define {P}_NV {law.nv}",
        f"#define {P}_NX {law.nx}",
        f"#define {P}_NU {law.nu}",
        f"#define {P}_NDX {law.ndx} /* length of x (-) x0 */",
        f"#define {P}_RATE_HZ {_num(0.0 if law.rate is None else law.rate)}"
        " /* controller rate designed for; 0.0: none */",
        f"#define {P}_DISCRETE {int(law.discrete)} /* 1: discrete-time gains, 0: continuous */",
        f"#define {P}_N_KNOTS {law.n_knots} /* 0 for a fixed-point law */",
    ]
    if law.kind == "trajectory":
        out += [
            f"#define {P}_T_START {_num(law.times[0])} /* [s] */",
            f"#define {P}_T_END {_num(law.times[-1])} /* [s] */",
        ]
    out += [
        "",
        f"#define {P}_OK {OK}",
        f"#define {P}_BEFORE_START {BEFORE_START}",
        f"#define {P}_AFTER_END {AFTER_END}",
        f"#define {P}_NOT_FINITE {NOT_FINITE}",
        "",
        '/* Names ("q:joint", "v:joint") and units of x, names and units of u. */',
        f"extern const char *const {p}_state_names[{P}_NX];",
        f"extern const char *const {p}_state_units[{P}_NX];",
        f"extern const char *const {p}_action_names[{P}_NU];",
        f"extern const char *const {p}_action_units[{P}_NU];",
        "",
        f"int {p}_control(double t, const double *x, double *u);",
        "",
        "#ifdef __cplusplus",
        "}",
        "#endif",
        "",
        f"#endif /* {P}_LAW_H */",
        "",
    ]
    return "\n".join(out)


def _strings(values: Iterable[str]) -> str:
    return (
        "{"
        + ", ".join('"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"' for v in values)
        + "}"
    )


def _source(law: ExportedLaw, p: str) -> str:
    P = p.upper()
    names, units = state_labels(law)
    out = [
        f"/* {p}_law.c: generated by parallel_lqr for the robot {law.robot_name!r}; "
        f"see {p}_law.h. */",
        f'#include "{p}_law.h"',
        "",
        "#include <math.h>",
        "",
        "/* The law must not fuse a * b + c into one rounding, or it would drift from the",
        " * Python law by an ulp; GCC does not contract in ISO C mode, clang needs asking. */",
        "#if defined(__clang__)",
        "#pragma STDC FP_CONTRACT OFF",
        "#endif",
        "",
        f"const char *const {p}_state_names[{P}_NX] = {_strings(names)};",
        f"const char *const {p}_state_units[{P}_NX] = {_strings(units)};",
        f"const char *const {p}_action_names[{P}_NU] = {_strings(law.actuated_names)};",
        f"const char *const {p}_action_units[{P}_NU] = {_strings(law.actuated_units)};",
        "",
    ]
    kinds = {s.kind for s in law.segments}
    trajectory = law.kind == "trajectory"
    if SPHERICAL in kinds:
        out.append(_QUAT.format(p=p))
        if trajectory:
            out += [_QUAT_INTEGRATE.format(p=p), _QUAT_INTERPOLATE.format(p=p)]
    out += [
        f"static int {p}_all_finite(const double *x, int n)",
        "{",
        "    int i;",
        "    for (i = 0; i < n; ++i)",
        "        if (!isfinite(x[i])) return 0;",
        "    return 1;",
        "}",
        "",
        "/* dx = x (-) x0: the tangent-space difference, joint by joint. */",
        f"static void {p}_difference(const double *x, const double *x0, double *dx)",
        "{",
        "    int i;",
        difference_code(law.segments, law.nq, law.nv, p),
        "}",
        "",
    ]
    if law.kind == "fixed_point":
        out += [
            "/* Held state x0, holding action u0 [N m or N], gain G = K~ U^T. */",
            f"static const double {p}_x0[{P}_NX] = {_array(law.x0)};",
            f"static const double {p}_u0[{P}_NU] = {_array(law.u0)};",
            f"static const double {p}_gain[{P}_NU][{P}_NDX] = {_array(law.gain)};",
            "",
            f"int {p}_control(double t, const double *x, double *u)",
            "{",
            f"    double dx[{P}_NDX];",
            "    int i, j;",
            "    (void)t; /* a fixed point does not depend on time */",
            f"    if (!{p}_all_finite(x, {P}_NX)) return {P}_NOT_FINITE;",
            f"    {p}_difference(x, {p}_x0, dx);",
            f"    for (i = 0; i < {P}_NU; ++i) {{",
            "        double acc = 0.0;",
            f"        for (j = 0; j < {P}_NDX; ++j) acc += {p}_gain[i][j] * dx[j];",
            f"        u[i] = {p}_u0[i] - acc;",
            "    }",
            f"    return {P}_OK;",
            "}",
            "",
        ]
        return "\n".join(out)
    n = law.n_knots
    if law.lie_group:
        interpolation = [f"    {p}_interpolate({p}_states[k], {p}_states[k + 1], w, x0);"]
        out += [
            "/* x0 = the state a fraction w of the way from knot a to knot b (on the manifold). */",
            f"static void {p}_interpolate(const double *a, const double *b, double w, double *x0)",
            "{",
            "    int i;",
            interpolate_code(law.segments, law.nq, law.nv, p),
            "}",
            "",
        ]
    else:  # a vector space: the Python law's x0 = s_k + w (s_k+1 - s_k), one loop
        interpolation = [
            f"    for (j = 0; j < {P}_NX; ++j)",
            f"        x0[j] = {p}_states[k][j] + w * ({p}_states[k + 1][j] - {p}_states[k][j]);",
        ]
    if law.uniform:
        search = [
            "        /* uniform knots: one division, as Trajectory.locate */",
            f"        k = (long)((t - {p}_times[0]) / ({p}_times[1] - {p}_times[0]));",
            f"        if (k > {n - 2}) k = {n - 2};",
        ]
    else:
        search = [
            "        /* the last knot at or before t (numpy.searchsorted(side='right') - 1) */",
            f"        long lo = 0, hi = {n - 1};",
            "        while (hi - lo > 1) {",
            "            long mid = lo + (hi - lo) / 2;",
            f"            if ({p}_times[mid] <= t) lo = mid; else hi = mid;",
            "        }",
            "        k = lo;",
        ]
    out += [
        "/* The schedule: knot times [s], reference states and actions, gains K~ U^T. */",
        f"static const double {p}_times[{n}] = {_array(law.times)};",
        f"static const double {p}_states[{n}][{P}_NX] = {_array(law.states)};",
        f"static const double {p}_actions[{n}][{P}_NU] = {_array(law.actions)};",
        f"static const double {p}_gains[{n}][{P}_NU][{P}_NDX] = {_array(law.gains)};",
        "",
        f"int {p}_control(double t, const double *x, double *u)",
        "{",
        f"    double x0[{P}_NX], dx[{P}_NDX], w;",
        "    long k;",
        f"    int i, j, code = {P}_OK;",
        f"    if (isnan(t) || !{p}_all_finite(x, {P}_NX)) return {P}_NOT_FINITE;",
        f"    if (t <= {p}_times[0]) {{",
        "        k = 0;",
        "        w = 0.0;",
        f"        if (t < {p}_times[0]) code = {P}_BEFORE_START;",
        f"    }} else if (t >= {p}_times[{n - 1}]) {{",
        f"        k = {n - 2};",
        "        w = 1.0;",
        f"        if (t > {p}_times[{n - 1}]) code = {P}_AFTER_END;",
        "    } else {",
        *search,
        f"        w = (t - {p}_times[k]) / ({p}_times[k + 1] - {p}_times[k]);",
        "    }",
        *interpolation,
        f"    {p}_difference(x, x0, dx);",
        f"    for (i = 0; i < {P}_NU; ++i) {{",
        f"        const double *g0 = {p}_gains[k][i], *g1 = {p}_gains[k + 1][i];",
        f"        double u0 = {p}_actions[k][i] + w * ({p}_actions[k + 1][i] - {p}_actions[k][i]);",
        "        double acc = 0.0;",
        f"        for (j = 0; j < {P}_NDX; ++j) acc += (g0[j] + w * (g1[j] - g0[j])) * dx[j];",
        "        u[i] = u0 - acc;",
        "    }",
        "    return code;",
        "}",
        "",
    ]
    return "\n".join(out)


def generate_c(law: ExportedLaw, prefix: str = "plqr") -> dict[str, str]:
    """The header and source of ``law`` as {file name: text}.

    Parameters
    ----------
    law:
        The tables to export.
    prefix:
        Prefix of every C name (``<prefix>_control``, ``<PREFIX>_NX``) and of the
        file names; lower case letters, digits and underscores.
    """
    if not _PREFIX.fullmatch(prefix):
        raise ExportError(
            f"C prefix {prefix!r}: expected a lower-case C identifier (letters, digits, _)"
        )
    return {f"{prefix}_law.h": _header(law, prefix), f"{prefix}_law.c": _source(law, prefix)}
