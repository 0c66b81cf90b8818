"""Writing an export to a folder, compiling it with the system C compiler, calling it from Python.

The law and the estimator (:class:`CompiledLaw`, :class:`CompiledEstimator`) alike.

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
from typing import Any

import numpy as np

from parallel_lqr.errors import ExportError
from parallel_lqr.export.codegen import NOT_FINITE, generate_c
from parallel_lqr.export.estimator import ExportedEstimator
from parallel_lqr.export.estimator_codegen import generate_estimator_c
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


# ------------------------------------------------------------------ estimator
@dataclass(frozen=True)
class CEstimatorExport:
    """The files of one estimator export (``<prefix>_estimator.h`` and ``.c``)."""

    header: Path
    source: Path
    prefix: str
    estimator: ExportedEstimator


def write_estimator_c(
    estimator: ExportedEstimator, folder: str | Path, *, prefix: str = "plqr"
) -> CEstimatorExport:
    """Write the header and source of the linear filter into ``folder`` (created if needed).

    Raises
    ------
    ExportError
        When ``folder`` is a file or a file there cannot be written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ExportError(f"{folder}: exists and is not a directory")
    files = generate_estimator_c(estimator, prefix)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        paths = {name: write_file(folder / name, text, "C export") for name, text in files.items()}
    except OSError as exc:
        raise ExportError(f"{folder}: cannot write the C export ({exc})") from None
    return CEstimatorExport(
        paths[f"{prefix}_estimator.h"], paths[f"{prefix}_estimator.c"], prefix, estimator
    )


def read_estimator_header(folder: str | Path, prefix: str = "plqr") -> dict[str, str]:
    """The ``#define`` constants of an estimator export, without ``<PREFIX>_EST_``.

    Raises
    ------
    ExportError
        When ``folder`` holds no ``<prefix>_estimator.h`` and ``.c``.
    """
    folder = Path(folder)
    header, source = folder / f"{prefix}_estimator.h", folder / f"{prefix}_estimator.c"
    for path in (header, source):
        if not path.is_file():
            raise ExportError(
                f"{folder}: no {path.name} here; write one with 'parallel-lqr export ROBOT --c "
                f"{folder} --sensors actuated'"
            )
    tag = prefix.upper() + "_EST_"
    return {
        k[len(tag) :]: v.strip('"')
        for k, v in _DEFINE.findall(header.read_text(encoding="utf-8"))
        if k.startswith(tag)
    }


class CompiledEstimator:
    """An exported C filter, compiled and loaded, behind the simulator's
    :class:`~parallel_lqr.simulation.Estimator` protocol.

    The filter's state is one numpy buffer of ``NSTATE`` doubles (the estimate, then
    z = [e; f]) handed to C at each call, as a hardware loop keeps it.

    Attributes
    ----------
    nx, nu, ny, nz:
        Sizes of x, u, y and of the filter's own state.
    rate:
        Sensor rate [Hz]: one call per sample.
    sensors:
        The sensors used to simulate readings (:meth:`measure`), if given.
    """

    name = "linear-kalman-c"

    def __init__(
        self, library_path: Path, prefix: str, constants: dict, sensors: Any = None
    ) -> None:
        try:
            import cffi
        except ImportError:  # pragma: no cover - cffi is in the [export] extra
            raise ExportError(
                "loading a compiled estimator needs cffi: pip install 'parallel-lqr[export]'"
            ) from None
        self.nx, self.nu = int(constants["NX"]), int(constants["NU"])
        self.ny, self.nz = int(constants["NY"]), int(constants["NZ"])
        self.n_state = int(constants["NSTATE"])
        self.rate = float(constants["RATE_HZ"])
        self.kind, self.robot_name = constants["KIND"], constants["ROBOT_NAME"]
        self.sensors = sensors
        ffi = cffi.FFI()
        ffi.cdef(
            f"int {prefix}_estimator_reset(double t, const double *x0, double *x_hat);\n"
            f"int {prefix}_estimator_update(double t, const double *y, const double *u_applied, "
            "double *x_hat);"
        )
        try:
            self._lib = ffi.dlopen(str(library_path))
        except OSError as exc:
            raise ExportError(
                f"{library_path}: cannot load the compiled estimator ({exc})"
            ) from None
        self._ffi = ffi
        self._reset = getattr(self._lib, f"{prefix}_estimator_reset")
        self._update = getattr(self._lib, f"{prefix}_estimator_update")
        self.state = np.zeros(self.n_state)
        self._state_ptr = ffi.from_buffer("double[]", self.state)
        self._started = False

    @property
    def estimate(self) -> np.ndarray:
        """The current estimate x^ (a copy)."""
        return self.state[: self.nx].copy()

    def _vector(self, values: Any, size: int, what: str) -> np.ndarray:
        arr = np.ascontiguousarray(values, dtype=float)
        if arr.shape != (size,):
            raise ExportError(f"expected {what} of shape ({size},), got {arr.shape}")
        return arr

    def reset(self, x0: np.ndarray, t: float = 0.0) -> np.ndarray:
        x0 = self._vector(x0, self.nx, "a state")
        code = self._reset(float(t), self._ffi.from_buffer("double[]", x0), self._state_ptr)
        if code == NOT_FINITE:
            raise ExportError("the initial estimate or time is not finite")
        self._started = True
        return self.estimate

    def due(self, t: float) -> bool:
        n = t * self.rate
        return abs(n - round(n)) < 1e-6

    def measure(self, x: np.ndarray, t: float, rng: np.random.Generator) -> np.ndarray | None:
        if self.sensors is None:
            raise ExportError("give the compiled estimator its sensors to simulate readings")
        return self.sensors.read(x, rng) if self.due(t) else None

    def step(self, t: float, y: np.ndarray, u: np.ndarray | None) -> tuple[int, np.ndarray]:
        """One C filter step; (return code, estimate)."""
        y = self._vector(y, self.ny, "a reading")
        buf = self._ffi.from_buffer
        u_ptr = self._ffi.NULL
        if u is not None:
            u = self._vector(u, self.nu, "an action")
            u_ptr = buf("double[]", u)
        code = self._update(float(t), buf("double[]", y), u_ptr, self._state_ptr)
        return code, self.estimate

    def update(self, t: float, y: np.ndarray | None, u: np.ndarray | None) -> np.ndarray:
        if not self._started:
            raise ExportError("reset the compiled estimator with an initial estimate first")
        if y is None:
            raise ExportError(
                f"the exported filter runs once per sensor sample ({self.rate:g} Hz): run the "
                "loop at the sensors' rate"
            )
        code, x = self.step(t, y, u)
        if code == NOT_FINITE:
            raise FloatingPointError("a reading or the applied action is not finite")
        return x

    def __repr__(self) -> str:
        return (
            f"CompiledEstimator({self.robot_name!r}, {self.kind}, nx={self.nx}, ny={self.ny}, "
            f"nz={self.nz})"
        )


def load_compiled_estimator(
    folder: str | Path, *, sensors: Any = None, prefix: str = "plqr"
) -> CompiledEstimator:
    """Compile the estimator export in ``folder`` (as :func:`load_compiled`) and load it.

    Parameters
    ----------
    folder:
        The export's folder (only read).
    sensors:
        A :class:`~parallel_lqr.sensors.Sensors`, to simulate readings in the loop.

    Raises
    ------
    ExportError
        When the folder holds no estimator export, or compilation fails.
    """
    folder = Path(folder)
    constants = read_estimator_header(folder, prefix)
    with tempfile.TemporaryDirectory(prefix="plqr-build-") as tmp:
        lib_path = compile_c(
            [folder / f"{prefix}_estimator.c"],
            Path(tmp) / f"lib{prefix}_estimator.so",
            shared=True,
        )
        return CompiledEstimator(lib_path, prefix, constants, sensors)


__all__ = [
    "C_FLAGS",
    "NOT_FINITE",
    "CEstimatorExport",
    "CExport",
    "CompiledEstimator",
    "CompiledLaw",
    "compile_c",
    "compiler",
    "load_compiled",
    "load_compiled_estimator",
    "read_estimator_header",
    "read_header",
    "write_c",
    "write_estimator_c",
]
