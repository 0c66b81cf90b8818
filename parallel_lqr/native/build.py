"""Building the native core once per machine, and loading it.

The C++ sources of this folder (every ``*.cpp``, with the headers beside them)
are compiled against the headers and libraries that the PyPI ``pin`` wheel
ships (``cmeel.prefix``), with Eigen from ``cmeel-eigen``, by the system C++
compiler (``$CXX``, default ``c++``), and loaded through cffi in ABI mode
(``ffi.dlopen``, no second compilation), as :mod:`parallel_lqr.export.build`
does for exported laws.

The library is built once per (sources, flags, compiler, Pinocchio version,
platform) into a cache folder (``$PARALLEL_LQR_CACHE``, default
``~/.cache/parallel_lqr``): under a file lock, in a private temporary folder,
then moved into place with an atomic rename, so concurrent processes (Dask
workers, process pools, pytest) build it once and never load a half-written
file.  A cached file that does not load (corrupt, truncated) is rebuilt.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from parallel_lqr.errors import NativeCoreError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

SOURCE_DIR = Path(__file__).resolve().parent
"""The folder of the core's C++ sources (package data of the wheel)."""

CACHE_ENV = "PARALLEL_LQR_CACHE"
"""Environment variable naming the cache folder of built libraries."""

CXX_FLAGS = (
    "-std=c++17",
    "-O2",
    "-fPIC",
    # no fused multiply-add: the same roundings as the Python path's numpy operations
    "-ffp-contract=off",
    "-DNDEBUG",
    "-Wall",
    "-Wno-deprecated-declarations",
)
"""Compiler flags of every translation unit (no ``-march``: Eigen then vectorises as
in the ``pin`` wheel, so Pinocchio's inline code rounds as its Python bindings do)."""

PINOCCHIO_DEFINES = (
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
    # calls use the explicit instantiations of libpinocchio_default (the bindings' code)
    "-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION",
)
"""The definitions of Pinocchio's CMake target (lib/cmake/pinocchio/pinocchioTargets.cmake)."""

LIBRARIES = ("-lpinocchio_default", "-lboost_serialization")

_SOURCE_SUFFIXES = (".cpp", ".hpp", ".h")
_FIX = "or set PARALLEL_LQR_NATIVE=0 to use the Python path without this message"


@dataclass(frozen=True)
class Toolchain:
    """How the core is compiled on this machine.

    Attributes
    ----------
    compiler:
        The C++ compiler command (``$CXX`` or ``c++``).
    prefix:
        The ``cmeel.prefix`` folder of the ``pin`` wheel (headers, libraries).
    eigen:
        The folder holding Eigen's headers (``.../include/eigen3``).
    """

    compiler: tuple[str, ...]
    prefix: Path
    eigen: Path

    @property
    def compile_flags(self) -> tuple[str, ...]:
        return (
            *CXX_FLAGS,
            *PINOCCHIO_DEFINES,
            f"-I{self.prefix / 'include'}",
            f"-I{self.eigen}",
        )

    @property
    def link_flags(self) -> tuple[str, ...]:
        lib = self.prefix / "lib"
        return ("-shared", f"-L{lib}", *LIBRARIES, f"-Wl,-rpath,{lib}")


@dataclass(frozen=True)
class NativeLibrary:
    """The loaded core: cffi's ``ffi`` and ``lib``, and how it was built."""

    ffi: Any
    lib: Any
    path: Path
    toolchain: Toolchain

    def describe(self) -> dict[str, Any]:
        """JSON-ready: the library file, the compiler and its flags."""
        return {
            "library": str(self.path),
            "compiler": " ".join(self.toolchain.compiler),
            "flags": " ".join((*CXX_FLAGS, *PINOCCHIO_DEFINES)),
        }


def cache_dir() -> Path:
    """The folder of built libraries: ``$PARALLEL_LQR_CACHE``, else
    ``$XDG_CACHE_HOME/parallel_lqr``, else ``~/.cache/parallel_lqr``."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "parallel_lqr"


def toolchain() -> Toolchain:
    """The compiler and the Pinocchio and Eigen folders.

    Raises
    ------
    NativeCoreError
        Naming what is missing (the compiler, Pinocchio's C++ files, Eigen) and the fix.
    """
    if fcntl is None:  # pragma: no cover - not POSIX
        raise NativeCoreError(f"not supported on {sys.platform}", _FIX)
    cmd = tuple(shlex.split(os.environ.get("CXX", "c++")) or ["c++"])
    if shutil.which(cmd[0]) is None:
        raise NativeCoreError(
            f"no C++ compiler: {cmd[0]!r} is not on the PATH",
            f"install one (apt-get install g++) or set CXX, {_FIX}",
        )
    import pinocchio

    here = Path(pinocchio.__file__).resolve()
    prefix = next((p for p in here.parents if p.name == "cmeel.prefix"), None)
    if prefix is None or not (prefix / "include" / "pinocchio" / "multibody.hpp").is_file():
        raise NativeCoreError(
            f"Pinocchio's C++ headers are not beside {here.parent} (not the PyPI 'pin' wheel?)",
            f"pip install 'pin>=4.1', {_FIX}",
        )
    candidates = [prefix] + [Path(p) / "cmeel.prefix" for p in sys.path if p]
    eigen = next(
        (
            c / "include" / "eigen3"
            for c in candidates
            if (c / "include" / "eigen3" / "Eigen" / "Core").is_file()
        ),
        None,
    )
    if eigen is None:
        raise NativeCoreError(
            "Eigen's headers are missing (cmeel.prefix/include/eigen3)",
            f"pip install 'cmeel-eigen>=3.4.1', {_FIX}",
        )
    return Toolchain(cmd, prefix, eigen)


def sources(source_dir: Path = SOURCE_DIR) -> list[Path]:
    """The C++ sources and headers of ``source_dir``, sorted by name."""
    return sorted(p for p in source_dir.iterdir() if p.suffix in _SOURCE_SUFFIXES and p.is_file())


def build_key(source_dir: Path, tools: Toolchain) -> str:
    """Hash of everything the library depends on: sources, flags, compiler, Pinocchio, platform."""
    import pinocchio

    digest = hashlib.sha256()
    for path in sources(source_dir):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    for part in (
        *tools.compiler,
        *tools.compile_flags,
        *tools.link_flags,
        pinocchio.__version__,
        sys.platform,
        platform.machine(),
    ):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:20]


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(path, "a+b") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def build_library(
    source_dir: Path = SOURCE_DIR,
    cache: Path | None = None,
    *,
    replace: os.stat_result | None = None,
) -> tuple[Path, Toolchain]:
    """The built library of ``source_dir`` in the cache, compiled first if needed.

    Parameters
    ----------
    source_dir:
        The folder of C++ sources (every ``*.cpp`` is a translation unit).
    cache:
        The cache folder (default :func:`cache_dir`).
    replace:
        The ``os.stat`` of a cached file that failed to load: rebuilt, unless
        another process has replaced it meanwhile.

    Raises
    ------
    NativeCoreError
        No compiler or headers, an unwritable cache, or a compile error (its
        first lines of diagnostics).
    """
    tools = toolchain()
    cache = cache_dir() if cache is None else Path(cache)
    key = build_key(source_dir, tools)
    path = cache / f"libplqcore-{key}.so"

    def fresh() -> bool:
        if not path.is_file():
            return False
        if replace is None:
            return True
        now = path.stat()
        return (now.st_ino, now.st_mtime_ns) != (replace.st_ino, replace.st_mtime_ns)

    if fresh():
        return path, tools
    try:
        cache.mkdir(parents=True, exist_ok=True)
        with _locked(cache / f"libplqcore-{key}.lock"):
            if not fresh():  # not built by another process while this one waited
                _compile(source_dir, tools, path)
    except OSError as exc:
        raise NativeCoreError(
            f"cannot write the cache folder {cache} ({exc.strerror or exc})",
            f"set {CACHE_ENV} to a writable folder, {_FIX}",
        ) from None
    return path, tools


def _compile(source_dir: Path, tools: Toolchain, path: Path) -> None:
    """Compile every ``*.cpp`` (in parallel), link, and move the library into place."""
    units = [p for p in sources(source_dir) if p.suffix == ".cpp"]
    print(
        f"parallel_lqr: compiling the native core ({len(units)} C++ files, a few minutes on "
        f"two cores, once per Pinocchio version) into {path.parent}",
        file=sys.stderr,
        flush=True,
    )
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=path.parent))
    try:
        objects = [work / f"{unit.stem}.o" for unit in units]

        def compile_unit(unit: Path, obj: Path) -> tuple[list[str], subprocess.CompletedProcess]:
            cmd = [*tools.compiler, *tools.compile_flags, "-c", str(unit), "-o", str(obj)]
            done = subprocess.run(
                cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=False
            )
            return cmd, done

        # one compiler per core: the next file starts as soon as one is done
        with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
            results = list(pool.map(compile_unit, units, objects))
        for cmd, done in results:
            if done.returncode != 0:
                _fail(cmd, done.stdout)
        tmp = work / path.name
        cmd = [*tools.compiler, *(str(o) for o in objects), "-o", str(tmp), *tools.link_flags]
        proc = subprocess.run(
            cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, check=False
        )
        if proc.returncode != 0:
            _fail(cmd, proc.stdout)
        os.replace(tmp, path)  # atomic: a reader sees the old file or the whole new one
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _fail(cmd: list[str], output: str) -> None:
    lines = [
        line for line in (output or "").splitlines() if "error" in line or "Error" in line
    ] or (output or "").splitlines()
    message = " | ".join(line.strip() for line in lines[:4])[:600]
    raise NativeCoreError(
        f"compiling the native core failed ({shlex.join(cmd[:1] + cmd[-3:])}): {message}",
        f"check the compiler (CXX) and the pin and cmeel-eigen installs, {_FIX}",
    )


def cdef(source_dir: Path = SOURCE_DIR) -> str:
    """The C declarations between the ``/* cdef begin */`` and ``/* cdef end */`` markers
    of the folder's headers (``api.h`` first), for cffi."""
    headers = sorted(source_dir.glob("*.h"), key=lambda p: (p.name != "api.h", p.name))
    parts = []
    for header in headers:
        text = header.read_text(encoding="utf-8")
        while "/* cdef begin */" in text:
            _, _, rest = text.partition("/* cdef begin */")
            block, _, text = rest.partition("/* cdef end */")
            parts.append(block)
    return "\n".join(parts)


def load_library(source_dir: Path = SOURCE_DIR, cache: Path | None = None) -> NativeLibrary:
    """Build (if needed) and load the core of ``source_dir``; a cached file that does not
    load is rebuilt once.

    Raises
    ------
    NativeCoreError
        When it cannot be built, or the rebuilt file does not load either.
    """
    try:
        import cffi
    except ImportError:
        raise NativeCoreError(
            "cffi is not installed", f"pip install 'cffi>=2.1.1', {_FIX}"
        ) from None
    path, tools = build_library(source_dir, cache)
    ffi = cffi.FFI()
    ffi.cdef(cdef(source_dir))
    try:
        lib = ffi.dlopen(str(path))
    except OSError:
        try:
            stale = path.stat()
        except OSError:
            stale = None
        path, tools = build_library(source_dir, cache, replace=stale)
        try:
            lib = ffi.dlopen(str(path))
        except OSError as exc:
            raise NativeCoreError(
                f"the rebuilt library {path} does not load ({exc})",
                f"remove {path.parent} and retry, {_FIX}",
            ) from None
    return NativeLibrary(ffi, lib, path, tools)
