"""Export of the control laws to dependency-free C99, and the compiled law back in Python.

The top layer of the package, beside the command line: it reads a finished
:class:`~parallel_lqr.lqr.FixedPointLQR` or :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR`
and writes a header and a source that need nothing beyond ``<math.h>``::

    from parallel_lqr.export import export_c, load_compiled

    export_c(FixedPointLQR(robot, holding_equilibrium(robot, "upright")), "out/")
    law = load_compiled("out/")      # built with cc -std=c99 -O2 -Wall -Werror
    u = law(x, t)                    # the same u as the Python law, bit for bit

and the linear counterpart of a Kalman filter (:func:`export_estimator_c`,
``plqr_estimator_update``), run back in Python by :func:`load_compiled_estimator`.

Modules: :mod:`~parallel_lqr.export.law` (the tables a law is made of),
:mod:`~parallel_lqr.export.codegen` (C text), :mod:`~parallel_lqr.export.build`
(files, compiler, cffi), :mod:`~parallel_lqr.export.timing` (a compiled timing loop),
:mod:`~parallel_lqr.export.estimator` (the linear filter's tables and its Python
reference) and :mod:`~parallel_lqr.export.estimator_codegen` (its C text).
"""

from __future__ import annotations

from pathlib import Path

from parallel_lqr.export.build import (
    C_FLAGS,
    CEstimatorExport,
    CExport,
    CompiledEstimator,
    CompiledLaw,
    compile_c,
    load_compiled,
    load_compiled_estimator,
    read_header,
    write_c,
    write_estimator_c,
)
from parallel_lqr.export.codegen import AFTER_END, BEFORE_START, NOT_FINITE, OK, generate_c
from parallel_lqr.export.estimator import ExportedEstimator, LinearKalman, exported_estimator
from parallel_lqr.export.estimator_codegen import generate_estimator_c
from parallel_lqr.export.law import ExportedLaw, JointSegment, exported_law, joint_segments


def export_c(
    controller, folder: str | Path, *, prefix: str = "plqr", info: tuple[str, ...] = ()
) -> CExport:
    """Write the C export of a fixed-point or trajectory LQR into ``folder``.

    Parameters
    ----------
    controller:
        A :class:`~parallel_lqr.lqr.FixedPointLQR` or
        :class:`~parallel_lqr.trajectory_lqr.TrajectoryLQR`.
    folder:
        Output folder (created if needed); ``<prefix>_law.h`` and ``<prefix>_law.c`` are
        written there.
    prefix:
        Prefix of the C names and files.
    info:
        Lines for the header's comment (how the law was designed).
    """
    return write_c(exported_law(controller, info=info), folder, prefix=prefix)


def export_estimator_c(
    estimator,
    folder: str | Path,
    *,
    lqr=None,
    prefix: str = "plqr",
    info: tuple[str, ...] = (),
) -> CEstimatorExport:
    """Write the linear counterpart of a Kalman filter into ``folder``.

    Parameters
    ----------
    estimator:
        A :class:`~parallel_lqr.kalman.SteadyStateKalman` or
        :class:`~parallel_lqr.kalman.TrajectoryKalman`.
    folder:
        Output folder; ``<prefix>_estimator.h`` and ``<prefix>_estimator.c`` are written.
    lqr:
        The trajectory LQR the filter shares its basis with (its B~ is reused).
    prefix, info:
        As for :func:`export_c`.
    """
    tables = exported_estimator(estimator, lqr=lqr, info=info)
    return write_estimator_c(tables, folder, prefix=prefix)


__all__ = [
    "AFTER_END",
    "BEFORE_START",
    "C_FLAGS",
    "NOT_FINITE",
    "OK",
    "CEstimatorExport",
    "CExport",
    "CompiledEstimator",
    "CompiledLaw",
    "ExportedEstimator",
    "ExportedLaw",
    "JointSegment",
    "LinearKalman",
    "compile_c",
    "export_c",
    "export_estimator_c",
    "exported_estimator",
    "exported_law",
    "generate_c",
    "generate_estimator_c",
    "joint_segments",
    "load_compiled",
    "load_compiled_estimator",
    "read_header",
    "write_c",
    "write_estimator_c",
]
