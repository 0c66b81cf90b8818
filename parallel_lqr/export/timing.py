"""How fast the exported law runs: a compiled C timing loop, and the Python call overhead.

:func:`time_c_law` compiles a small C program with the export (the same flags as
:func:`~parallel_lqr.export.load_compiled`), feeds it states and times read from a
file, and reports the wall time per ``<prefix>_control`` call measured in C with
``clock_gettime(CLOCK_MONOTONIC)``.  :func:`time_python_calls` measures, separately,
what calling the compiled law from Python costs (the bare cffi call and the
:class:`~parallel_lqr.export.CompiledLaw` wrapper).  The benchmark suite
(:mod:`parallel_lqr.bench.c_export`) puts both together; timings belong in
benchmarks only, never in tests.
"""

from __future__ import annotations

import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.export.build import (
    CompiledLaw,
    compile_c,
    read_estimator_header,
    read_header,
)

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
    double *samples, u[{P}_NU], sink = 0.0, total = 0.0, best = -1.0, pass;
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
    for (k = 0; k < r; ++k) {{ /* each pass timed alone: the best one is not preempted */
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (i = 0; i < n; ++i) {{
            {p}_control(samples[i * ({P}_NX + 1)], samples + i * ({P}_NX + 1) + 1, u);
            sink += u[0];
        }}
        clock_gettime(CLOCK_MONOTONIC, &b);
        pass = (double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec);
        total += pass;
        if (best < 0.0 || pass < best) best = pass;
    }}
    printf("%.6f %.6f %.17g\n", total / ((double)n * (double)r), best / (double)n, sink);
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
    rounds: int = 1,
    prefix: str = "plqr",
) -> tuple[np.ndarray, np.ndarray]:
    """Seconds per ``<prefix>_control`` call, measured by a compiled C loop.

    Returns two arrays with one figure per round: the mean over all passes, and the
    best pass (the cost of the code itself when the machine is shared: a pass of a
    few hundred microseconds that no other process interrupted).

    Parameters
    ----------
    folder:
        The export.
    times, states:
        Samples (n,) [s] and (n, nx) the loop cycles through (each call reads a new
        sample, so the knot search and the cache see realistic inputs).
    repeats:
        Passes over the samples inside one timed region.
    rounds:
        Runs of the timing program (one figure each).
    """
    folder = Path(folder)
    constants = read_header(folder, prefix)
    nx = int(constants["NX"])
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != nx or len(times) != states.shape[0]:
        raise ExportError(f"timing samples: expected (n,) times and (n, {nx}) states")
    table = np.ascontiguousarray(np.column_stack([np.asarray(times, dtype=float), states]))
    mean, best = [], []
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
        for _ in range(max(1, rounds)):
            proc = subprocess.run(
                [str(exe), str(data), str(table.shape[0]), str(repeats)],
                capture_output=True,
                text=True,
                check=False,
            )
            if proc.returncode != 0:
                raise ExportError(
                    f"the timing loop failed (exit {proc.returncode}): {proc.stderr.strip()}"
                )
            fields = proc.stdout.split()
            mean.append(1e-9 * float(fields[0]))
            best.append(1e-9 * float(fields[1]))
    return np.array(mean), np.array(best)


_ESTIMATOR_MAIN = r"""/* Timing loop for {p}_estimator_update: n samples (t, y, u), r passes. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "{p}_estimator.h"

#define ROW (1 + {E}_NY + {E}_NU)

int main(int argc, char **argv)
{{
    FILE *f;
    long n, r, i, k;
    double *samples, x_hat[{E}_NSTATE], sink = 0.0, total = 0.0, best = -1.0, pass;
    struct timespec a, b;
    if (argc != 4) return 2;
    n = atol(argv[2]);
    r = atol(argv[3]);
    samples = malloc(sizeof(double) * (size_t)n * ROW);
    f = fopen(argv[1], "rb");
    if (!samples || !f || fread(samples, sizeof(double) * ROW, (size_t)n, f) != (size_t)n)
        return 3;
    fclose(f);
    {p}_estimator_reset(samples[0], {p}_estimator_start, x_hat);
    for (i = 0; i < n; ++i) {{ /* warm-up pass */
        const double *s = samples + i * ROW;
        {p}_estimator_update(s[0], s + 1, s + 1 + {E}_NY, x_hat);
        sink += x_hat[0];
    }}
    for (k = 0; k < r; ++k) {{
        {p}_estimator_reset(samples[0], {p}_estimator_start, x_hat);
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (i = 0; i < n; ++i) {{
            const double *s = samples + i * ROW;
            {p}_estimator_update(s[0], s + 1, s + 1 + {E}_NY, x_hat);
            sink += x_hat[0];
        }}
        clock_gettime(CLOCK_MONOTONIC, &b);
        pass = (double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec);
        total += pass;
        if (best < 0.0 || pass < best) best = pass;
    }}
    printf("%.6f %.6f %.17g\n", total / ((double)n * (double)r), best / (double)n, sink);
    free(samples);
    return 0;
}}
"""


def _run_timing(exe: Path, data: Path, n: int, repeats: int, rounds: int) -> tuple:
    mean, best = [], []
    for _ in range(max(1, rounds)):
        proc = subprocess.run(
            [str(exe), str(data), str(n), str(repeats)], capture_output=True, text=True, check=False
        )
        if proc.returncode != 0:
            raise ExportError(
                f"the timing loop failed (exit {proc.returncode}): {proc.stderr.strip()}"
            )
        fields = proc.stdout.split()
        mean.append(1e-9 * float(fields[0]))
        best.append(1e-9 * float(fields[1]))
    return np.array(mean), np.array(best)


def time_c_estimator(
    folder: str | Path,
    times: np.ndarray,
    readings: np.ndarray,
    actions: np.ndarray,
    *,
    repeats: int = 200,
    rounds: int = 1,
    prefix: str = "plqr",
) -> tuple[np.ndarray, np.ndarray]:
    """Seconds per ``<prefix>_estimator_update`` call, measured by a compiled C loop
    over the samples (t, y, u_applied) in order (the filter runs on, one buffer);
    (mean over the passes, best pass) per round, as :func:`time_c_law`."""
    folder = Path(folder)
    constants = read_estimator_header(folder, prefix)
    ny, nu = int(constants["NY"]), int(constants["NU"])
    readings, actions = np.asarray(readings, dtype=float), np.asarray(actions, dtype=float)
    n = len(times)
    if readings.shape != (n, ny) or actions.shape != (n, nu):
        raise ExportError(f"timing samples: expected (n,) times, (n, {ny}) y and (n, {nu}) u")
    table = np.ascontiguousarray(np.column_stack([np.asarray(times, float), readings, actions]))
    with tempfile.TemporaryDirectory(prefix="plqr-timing-") as tmp:
        tmp_path = Path(tmp)
        main = tmp_path / "timing_estimator.c"
        text = _ESTIMATOR_MAIN.format(p=prefix, E=prefix.upper() + "_EST")
        main.write_text(text, encoding="utf-8")
        exe = compile_c(
            [main, folder / f"{prefix}_estimator.c"],
            tmp_path / "timing",
            shared=False,
            extra=(f"-I{folder}",),
        )
        data = tmp_path / "samples.bin"
        table.tofile(data)
        return _run_timing(exe, data, n, repeats, rounds)


def time_python_calls(
    law: CompiledLaw, times: np.ndarray, states: np.ndarray, *, rounds: int = 5
) -> dict[str, np.ndarray]:
    """Seconds per call from Python, one figure per round: the bare cffi call
    (``cffi``, buffers prepared beforehand) and ``law(x, t)`` (``wrapper``, which
    converts x and allocates u on each call)."""
    states = np.ascontiguousarray(states, dtype=float)
    u = np.empty(law.nu)
    fn, u_ptr = law._fn, law._ffi.from_buffer("double[]", u)
    pointers = [law._ffi.from_buffer("double[]", s) for s in states]
    ts = [float(t) for t in times]
    n = len(ts)
    raw, wrapped = [], []
    for _ in range(max(1, rounds)):
        start = time.perf_counter()
        for i in range(n):
            fn(ts[i], pointers[i], u_ptr)
        raw.append((time.perf_counter() - start) / n)
        start = time.perf_counter()
        for i in range(n):
            law(states[i], ts[i])
        wrapped.append((time.perf_counter() - start) / n)
    return {"cffi": np.array(raw), "wrapper": np.array(wrapped)}
