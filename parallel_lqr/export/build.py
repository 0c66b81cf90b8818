"""Writing an export to a folder, compiling it with the system C compiler, calling it from Python.

:func:`load_compiled` builds the exported law as a shared library with
``cc -std=c99 -O2 -Wall -Werror`` (the compiler from ``$CC`` if set) and loads it
through cffi (ABI mode, no second compilation), so tests and the simulator can run
the C law in the loop:
a :class:`CompiledLaw` is called as ``u = law(x, t)``, like the Python laws.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.export.codegen import NOT_FINITE, generate_c
from parallel_lqr.export.law import ExportedLaw
from parallel_lqr.files import write_file

C_FLAGS = ("-std=c99", "-O2", "-Wall", "-Werror")
"""Flags every export is compiled with (the tests and :func:`load_compiled`)."""


def compiler() -> list[str]:
    """The C compiler command: ``$CC`` if set, else ``cc``.

    Raises
    ------
    ExportError
        When no such program is on the PATH.
    """
    cmd = shlex.split(os.environ.get("CC", "cc")) or ["cc"]
    if shutil.which(cmd[0]) is None:
        raise ExportError(
            f"no C compiler: {cmd[0]!r} is not on the PATH (install gcc or clang, or set CC)"
        )
    return cmd


def compile_c(
    sources: list[Path], output: Path, *, shared: bool, extra: tuple[str, ...] = ()
) -> Path:
    """Compile C99 ``sources`` into ``output`` (a shared library or an executable).

    Raises
    ------
    ExportError
        With the compiler's first lines of diagnostics when it fails.
    """
    cmd = [*compiler(), *C_FLAGS, *extra]
    if shared:
        cmd += ["-fPIC", "-shared"]
    cmd += [str(s) for s in sources] + ["-o", str(output), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        message = " | ".join((proc.stderr or proc.stdout).strip().splitlines()[:6])
        raise ExportError(f"C compilation failed ({' '.join(cmd)}): {message}")
    return output


@dataclass(frozen=True)
class CExport:
    """The files of one C export.

    Attributes
    ----------
    header, source:
        Paths of ``<prefix>_law.h`` and ``<prefix>_law.c``.
    prefix:
        Prefix of the C names.
    law:
        The tables that were exported.
    """

    header: Path
    source: Path
    prefix: str
    law: ExportedLaw


def write_c(law: ExportedLaw, folder: str | Path, *, prefix: str = "plqr") -> CExport:
    """Write the header and source of ``law`` into ``folder`` (created if needed).

    Raises
    ------
    ExportError
        When ``folder`` is a file or an export file there cannot be written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"{folder}: exists and is not a directory")
    files = generate_c(law, prefix)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        paths = {}
        for name, text in files.items():
            paths[name] = write_file(folder / name, text, "C export")
    except OSError as exc:
        raise ExportError(f"{folder}: cannot write the C export ({exc})") from None
    return CExport(paths[f"{prefix}_law.h"], paths[f"{prefix}_law.c"], prefix, law)


_DEFINE = re.compile(r"^#define (\w+) (\S+)", re.MULTILINE)


def read_header(folder: str | Path, prefix: str = "plqr") -> dict[str, str]:
    """The ``#define`` constants of an export's header, without the prefix (``NX``: ``"8"``).

    Raises
    ------
    ExportError
        When ``folder`` holds no ``<prefix>_law.h`` and ``<prefix>_law.c``.
    """
    folder = Path(folder)
    header, source = folder / f"{prefix}_law.h", folder / f"{prefix}_law.c"
    for path in (header, source):
        if not path.is_file():
            raise ExportError(
                f"{folder}: no {path.name} here; write one with 'parallel-lqr export ROBOT --c "
                f"{folder}' or parallel_lqr.export.write_c"
            )
    tag = prefix.upper() + "_"
    return {
        k[len(tag) :]: v.strip('"')
        for k, v in _DEFINE.findall(header.read_text(encoding="utf-8"))
        if k.startswith(tag)
    }


class CompiledLaw:
    """An exported C law, compiled and loaded: ``u = law(x, t)`` like the Python laws.

    Attributes
    ----------
    folder:
        The export's folder.
    nx, nu:
        Sizes of x and u.
    kind:
        ``"fixed_point"`` or ``"trajectory"``.
    robot_name:
        The robot the law was designed for.
    """

    def __init__(self, folder: Path, library_path: Path, prefix: str, constants: dict) -> None:
        try:
            import cffi
        except ImportError:  # pragma: no cover - cffi is in the [export] extra
            raise ExportError(
                "loading a compiled law needs cffi: pip install 'parallel-lqr[export]'"
            ) from None
        self.folder = folder
        self.prefix = prefix
        self.nx = int(constants["NX"])
        self.nu = int(constants["NU"])
        self.kind = constants["LAW_KIND"]
        self.robot_name = constants["ROBOT_NAME"]
        ffi = cffi.FFI()
        ffi.cdef(f"int {prefix}_control(double t, const double *x, double *u);")
        try:
            self._lib = ffi.dlopen(str(library_path))  # keeps the library mapped
        except OSError as exc:
            raise ExportError(f"{library_path}: cannot load the compiled law ({exc})") from None
        self._ffi = ffi
        self._fn = getattr(self._lib, f"{prefix}_control")

    def control(self, x: np.ndarray, t: float = 0.0) -> tuple[int, np.ndarray]:
        """The return code of ``<prefix>_control`` and u (NaN where C wrote nothing)."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (self.nx,):
            raise ExportError(f"expected a state of shape ({self.nx},), got {x.shape}")
        u = np.empty(self.nu)
        buf = self._ffi.from_buffer
        code = self._fn(t, buf("double[]", x), buf("double[]", u))
        if code == NOT_FINITE:
            u[:] = np.nan
        return code, u

    def __call__(self, x: np.ndarray, t: float = 0.0) -> np.ndarray:
        """u = pi(x, t) from the C law; all NaN when C refuses a non-finite input."""
        return self.control(x, t)[1]

    def __repr__(self) -> str:
        return f"CompiledLaw({self.robot_name!r}, {self.kind}, nx={self.nx}, nu={self.nu})"


def load_compiled(folder: str | Path, *, prefix: str = "plqr") -> CompiledLaw:
    """Compile the C export in ``folder`` with the system compiler and load it.

    The library is built in a temporary folder (the export's folder is only read)
    with ``cc -std=c99 -O2 -Wall -Werror -fPIC -shared``.

    Raises
    ------
    ExportError
        When the folder holds no export, no compiler is found or compilation fails.
    """
    folder = Path(folder)
    constants = read_header(folder, prefix)
    with tempfile.TemporaryDirectory(prefix="plqr-build-") as tmp:
        lib_path = compile_c(
            [folder / f"{prefix}_law.c"], Path(tmp) / f"lib{prefix}_law.so", shared=True
        )
        # the mapping stays valid after the temporary file is removed
        return CompiledLaw(folder, lib_path, prefix, constants)


__all__ = [
    "C_FLAGS",
    "NOT_FINITE",
    "CExport",
    "CompiledLaw",
    "compile_c",
    "compiler",
    "load_compiled",
    "read_header",
    "write_c",
]
