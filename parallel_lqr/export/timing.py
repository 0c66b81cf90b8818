"""How fast the exported law runs: a compiled C timing loop, and the Python call overhead.

:func:`time_c_law` compiles a small C program with the export (the same flags as
:func:`~parallel_lqr.export.load_compiled`), feeds it states and times read from a
file, and reports the wall time per ``<prefix>_control`` call measured in C with
``clock_gettime(CLOCK_MONOTONIC)``.  :func:`time_python_calls` measures, separately,
what calling the compiled law from Python costs (the bare cffi call and the
:class:`~parallel_lqr.export.CompiledLaw` wrapper).  :func:`export_benchmark` puts
both together for the fixed-point and the trajectory law of a robot; the benchmark
suite calls it.  Timings belong in benchmarks only, never in tests.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.export.build import CompiledLaw, compile_c, load_compiled, read_header, write_c
from parallel_lqr.export.law import exported_law
from parallel_lqr.lqr import FixedPointLQR, TrajectoryLQR
from parallel_lqr.preload import holding_equilibrium

_TIMING_MAIN = r"""/* Timing loop for {p}_control: n samples (t, x), r timed passes over them. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{p}_law.h"

int main(int argc, char **argv)
{{
    FILE *f;
    long n, r, i, k;
    double *samples, u[{P}_NU], sink = 0.0, elapsed;
    struct timespec a, b;
    if (argc != 4) return 2;
    n = atol(argv[2]);
    r = atol(argv[3]);
    samples = malloc(sizeof(double) * (size_t)n * ({P}_NX + 1));
    f = fopen(argv[1], "rb");
    if (!samples || !f || fread(samples, sizeof(double) * ({P}_NX + 1), (size_t)n, f) != (size_t)n)
        return 3;
    fclose(f);
    for (i = 0; i < n; ++i) {{ /* warm-up pass */
        {p}_control(samples[i * ({P}_NX + 1)], samples + i * ({P}_NX + 1) + 1, u);
        sink += u[0];
    }}
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (k = 0; k < r; ++k)
        for (i = 0; i < n; ++i) {{
            {p}_control(samples[i * ({P}_NX + 1)], samples + i * ({P}_NX + 1) + 1, u);
            sink += u[0];
        }}
    clock_gettime(CLOCK_MONOTONIC, &b);
    elapsed = (double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec);
    printf("%.6f %.17g\n", elapsed / ((double)n * (double)r), sink);
    free(samples);
    return 0;
}}
"""


def time_c_law(
    folder: str | Path,
    times: np.ndarray,
    states: np.ndarray,
    *,
    repeats: int = 200,
    prefix: str = "plqr",
) -> float:
    """Nanoseconds per ``<prefix>_control`` call, measured by a compiled C loop.

    Parameters
    ----------
    folder:
        The export.
    times, states:
        Samples (n,) [s] and (n, nx) the loop cycles through (each call reads a new
        sample, so the knot search and the cache see realistic inputs).
    repeats:
        Passes over the samples inside the timed region.
    """
    folder = Path(folder)
    constants = read_header(folder, prefix)
    nx = int(constants["NX"])
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != nx or len(times) != states.shape[0]:
        raise ExportError(f"timing samples: expected (n,) times and (n, {nx}) states")
    table = np.ascontiguousarray(np.column_stack([np.asarray(times, dtype=float), states]))
    with tempfile.TemporaryDirectory(prefix="plqr-timing-") as tmp:
        tmp_path = Path(tmp)
        main = tmp_path / "timing_main.c"
        main.write_text(_TIMING_MAIN.format(p=prefix, P=prefix.upper()), encoding="utf-8")
        exe = compile_c(
            [main, folder / f"{prefix}_law.c"],
            tmp_path / "timing",
            shared=False,
            extra=(f"-I{folder}",),
        )
        data = tmp_path / "samples.bin"
        table.tofile(data)
        proc = subprocess.run(
            [str(exe), str(data), str(table.shape[0]), str(repeats)],
            capture_output=True,
            text=True,
            check=False,
        )
    if proc.returncode != 0:
        raise ExportError(f"the timing loop failed (exit {proc.returncode}): {proc.stderr.strip()}")
    return float(proc.stdout.split()[0])


def time_python_calls(
    law: CompiledLaw, times: np.ndarray, states: np.ndarray, *, repeats: int = 20
) -> dict[str, float]:
    """Nanoseconds per call from Python: the bare cffi call (buffers prepared beforehand)
    and ``law(x, t)`` (which converts x and allocates u each time)."""
    states = np.ascontiguousarray(states, dtype=float)
    u = np.empty(law.nu)
    fn, u_ptr = law._fn, law._ffi.from_buffer("double[]", u)
    pointers = [law._ffi.from_buffer("double[]", s) for s in states]
    ts = [float(t) for t in times]
    n = len(ts)
    best_raw = best_wrapped = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(n):
            fn(ts[i], pointers[i], u_ptr)
        best_raw = min(best_raw, time.perf_counter() - start)
        start = time.perf_counter()
        for i in range(n):
            law(states[i], ts[i])
        best_wrapped = min(best_wrapped, time.perf_counter() - start)
    return {"cffi_ns": 1e9 * best_raw / n, "wrapper_ns": 1e9 * best_wrapped / n}


def _time_python_law(controller: Any, times: np.ndarray, states: np.ndarray, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for t, x in zip(times, states, strict=True):
            controller(x, t)
        best = min(best, time.perf_counter() - start)
    return 1e9 * best / len(times)


def export_benchmark(
    robot: Any, reference: Any, *, quick: bool = False, seed: int = 0
) -> dict[str, Any]:
    """C export figures: the fixed point at the default hold pose, the law along ``reference``.

    Returns, for ``fixed_point`` and ``trajectory``: ``c_ns`` (compiled C loop),
    ``cffi_ns`` and ``wrapper_ns`` (calls from Python), ``python_ns`` (the Python
    law), the number of knots, and the targets of issue 21 (< 50 ns, < 200 ns).
    """
    rng = np.random.default_rng(seed)
    n = 256 if quick else 4096
    pose = "upright" if "upright" in robot.pose_names else robot.default_pose_name()
    fixed = FixedPointLQR(robot, holding_equilibrium(robot, pose))
    tracking = TrajectoryLQR(robot, reference)
    out: dict[str, Any] = {}
    for name, ctrl, target in (("fixed_point", fixed, 50.0), ("trajectory", tracking, 200.0)):
        if name == "fixed_point":
            ts = np.zeros(n)
            xs = fixed.result.x0 + 0.01 * rng.standard_normal((n, robot.nx))
        else:
            ts = rng.uniform(reference.times[0], reference.times[-1], n)
            xs = np.array([reference.at(t)[0] for t in ts])
            xs += 0.01 * rng.standard_normal(xs.shape)
        with tempfile.TemporaryDirectory(prefix="plqr-bench-") as tmp:
            write_c(exported_law(ctrl), tmp)
            c_ns = time_c_law(tmp, ts, xs, repeats=20 if quick else 400)
            law = load_compiled(tmp)
        calls = time_python_calls(law, ts, xs, repeats=3 if quick else 10)
        out[name] = {
            "c_ns": c_ns,
            **calls,
            "python_ns": _time_python_law(ctrl, ts, xs, 1 if quick else 3),
            "knots": int(reference.times.size) if name == "trajectory" else 0,
            "target_ns": target,
            "met": bool(c_ns < target),
        }
    return out
