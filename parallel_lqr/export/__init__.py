"""Export of the control laws to dependency-free C99, and the compiled law back in Python.

The top layer of the package, beside the command line: it reads a finished
:class:`~parallel_lqr.lqr.FixedPointLQR` or :class:`~parallel_lqr.lqr.TrajectoryLQR`
and writes a header and a source that need nothing beyond ``<math.h>``::

    from parallel_lqr.export import export_c, load_compiled

    export_c(FixedPointLQR(robot, holding_equilibrium(robot, "upright")), "out/")
    law = load_compiled("out/")      # built with cc -std=c99 -O2 -Wall -Werror
    u = law(x, t)                    # the same u as the Python law, bit for bit

Modules: :mod:`~parallel_lqr.export.law` (the tables a law is made of),
:mod:`~parallel_lqr.export.codegen` (C text), :mod:`~parallel_lqr.export.build`
(files, compiler, cffi), :mod:`~parallel_lqr.export.timing` (a compiled timing loop).
"""

from __future__ import annotations

from pathlib import Path

from parallel_lqr.export.build import (
    C_FLAGS,
    CExport,
    CompiledLaw,
    compile_c,
    load_compiled,
    read_header,
    write_c,
)
from parallel_lqr.export.codegen import AFTER_END, BEFORE_START, NOT_FINITE, OK, generate_c
from parallel_lqr.export.law import ExportedLaw, JointSegment, exported_law, joint_segments


def export_c(
    controller, folder: str | Path, *, prefix: str = "plqr", info: tuple[str, ...] = ()
) -> CExport:
    """Write the C export of a fixed-point or trajectory LQR into ``folder``.

    Parameters
    ----------
    controller:
        A :class:`~parallel_lqr.lqr.FixedPointLQR` or :class:`~parallel_lqr.lqr.TrajectoryLQR`.
    folder:
        Output folder (created if needed); ``<prefix>_law.h`` and ``<prefix>_law.c`` are
        written there.
    prefix:
        Prefix of the C names and files.
    info:
        Lines for the header's comment (how the law was designed).
    """
    return write_c(exported_law(controller, info=info), folder, prefix=prefix)


__all__ = [
    "AFTER_END",
    "BEFORE_START",
    "C_FLAGS",
    "NOT_FINITE",
    "OK",
    "CExport",
    "CompiledLaw",
    "ExportedLaw",
    "JointSegment",
    "compile_c",
    "export_c",
    "exported_law",
    "generate_c",
    "joint_segments",
    "load_compiled",
    "read_header",
    "write_c",
]
