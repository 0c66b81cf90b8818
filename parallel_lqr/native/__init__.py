"""The native core: g, the plant's step and the exact derivatives in C++, on
Pinocchio's own C++ library.

What remains of a simulation step once the Python around Pinocchio's calls is
as lean as it gets is the Python itself: the core moves that glue into C++
(``core.cpp``, on the handle of ``core.hpp``, behind the C interface of
``api.h``).  The library is compiled on first use with the system C++ compiler
against the headers and libraries of the ``pin`` wheel and ``cmeel-eigen``,
cached per machine (:mod:`parallel_lqr.native.build`), and loaded with cffi.

:class:`~parallel_lqr.dynamics.ConstrainedDynamics` and
:class:`~parallel_lqr.plant.PinocchioPlant` use it when it is there; their
Python code stays the reference that the core reproduces bit for bit (the
fused derivative of ``derivatives.cpp`` to 1e-12 relative), and the fallback
when it cannot be built (a
:class:`~parallel_lqr.errors.NativeCoreWarning` says why and what to do).
``PARALLEL_LQR_NATIVE=0`` forces the Python path.
"""

from parallel_lqr.native.build import NativeLibrary, Toolchain, cache_dir, load_library
from parallel_lqr.native.core import (
    NATIVE_ENV,
    NativeCore,
    library,
    native_core,
    native_mode,
    native_status,
)

__all__ = [
    "NATIVE_ENV",
    "NativeCore",
    "NativeLibrary",
    "Toolchain",
    "cache_dir",
    "library",
    "load_library",
    "native_core",
    "native_mode",
    "native_status",
]
