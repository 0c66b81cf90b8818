"""One robot's native core: g and the plant's RK4 step in C++.

:func:`native_core` makes the handle of a robot (its Pinocchio model, loop
closures, actuated joints and proximal settings crossing into C++ as plain
arrays), or returns ``None`` when the core cannot be had, with a
:class:`~parallel_lqr.errors.NativeCoreWarning` naming the cause and the fix.
``PARALLEL_LQR_NATIVE=0`` always takes the Python path, ``=1`` makes a missing
core an error (:class:`~parallel_lqr.errors.NativeCoreError`).

The C++ repeats the Python path's operations in the same order, so g and the
state of a step are the same doubles as :mod:`parallel_lqr.dynamics` and
:mod:`parallel_lqr.plant` give (the tests hold them bit-identical); the drift
of a step equals :meth:`ParallelRobot.drift` to rounding (numpy's dot products
sum in another order), within 1e-14 relative or 1e-18 absolute.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from parallel_lqr.errors import NativeCoreError, NativeCoreWarning
from parallel_lqr.native.build import SOURCE_DIR, NativeLibrary, cache_dir, load_library

if TYPE_CHECKING:
    import pinocchio as pin

    from parallel_lqr.robot import ParallelRobot

NATIVE_ENV = "PARALLEL_LQR_NATIVE"
"""``0``: the Python path only; ``1``: the native core or an error; unset: the native
core when it can be built, else the Python path with a warning."""

OK, NOT_CONVERGED = 0, 1
"""Return codes of the C functions (``plq_code`` in api.h)."""

_F8 = np.dtype(np.float64)

_loaded: dict[tuple[Path, str], NativeLibrary | NativeCoreError] = {}


def native_mode() -> str:
    """``"off"``, ``"required"`` or ``"auto"``, from :data:`NATIVE_ENV`.

    Raises
    ------
    NativeCoreError
        When the variable holds anything else (a typo must not pass for "auto").
    """
    raw = os.environ.get(NATIVE_ENV, "")
    value = raw.strip().lower()
    if value in ("0", "off", "false", "no"):
        return "off"
    if value in ("1", "on", "true", "yes"):
        return "required"
    if value in ("", "auto"):
        return "auto"
    raise NativeCoreError(
        f"{NATIVE_ENV} is {raw[:40]!r}",
        "set it to 0 (the Python path), 1 (the core, an error if it cannot be built), "
        "auto or nothing (the core if it builds)",
    )


def library(source_dir: Path = SOURCE_DIR) -> NativeLibrary:
    """The loaded core library, built on first use (once per process and cache folder).

    Raises
    ------
    NativeCoreError
        When it cannot be built or loaded (remembered: not retried in this process).
    """
    key = (source_dir, str(cache_dir()))
    found = _loaded.get(key)
    if found is None:
        try:
            found = load_library(source_dir)
        except NativeCoreError as exc:
            found = exc
        _loaded[key] = found
    if isinstance(found, NativeCoreError):
        raise found
    return found


def native_status() -> dict[str, Any]:
    """Whether the native core is in use, and how it was built (for ``bench``)."""
    mode = native_mode()
    if mode == "off":
        return {"used": False, "reason": f"{NATIVE_ENV}=0"}
    try:
        lib = library()
    except NativeCoreError as exc:
        return {"used": False, "reason": str(exc)}
    return {"used": True, **lib.describe()}


class NativeCore:
    """The C++ handle of one robot's dynamics (``plq_core`` in core.hpp).

    Parameters
    ----------
    robot:
        The robot: its Pinocchio model is copied into C++ (``saveToString``).
    proximal:
        The proximal settings of ``constraintDynamics`` (accuracies, mu, iterations).
    lib:
        The loaded library (default :func:`library`).
    """

    def __init__(
        self, robot: ParallelRobot, proximal: pin.ProximalSettings, lib: NativeLibrary | None = None
    ) -> None:
        lib = library() if lib is None else lib
        ffi, c = lib.ffi, lib.lib
        model = robot.model
        text = model.saveToString().encode()
        sizes, joints, placements, frames = [], [], [], []
        for closure in robot.closures:
            fa, fb = model.frames[closure.frame_a], model.frames[closure.frame_b]
            sizes.append(closure.size)
            joints += [fa.parentJoint, fb.parentJoint]
            frames += [closure.frame_a, closure.frame_b]
            for frame in (fa, fb):
                placements += frame.placement.rotation.flatten(order="F").tolist()
                placements += frame.placement.translation.tolist()
        error = ffi.new("char[]", 512)
        handle = c.plq_create(
            text,
            len(text),
            len(sizes),
            ffi.new("int[]", sizes),
            ffi.new("int[]", joints),
            ffi.new("double[]", placements),
            ffi.new("int[]", frames),
            int(robot.rows.size),
            ffi.new("int[]", robot.rows.tolist()),
            robot.nu,
            ffi.new("int[]", robot.actuated_v.tolist()),
            proximal.absolute_accuracy,
            proximal.relative_accuracy,
            proximal.mu,
            proximal.max_iter,
            error,
            512,
        )
        if handle == ffi.NULL:
            raise NativeCoreError(
                f"{robot.name}: the native core refused the model "
                f"({ffi.string(error).decode(errors='replace')})",
                "report it; PARALLEL_LQR_NATIVE=0 uses the Python path",
            )
        self.handle = ffi.gc(handle, c.plq_destroy)
        if (c.plq_nq(self.handle), c.plq_nv(self.handle)) != (robot.nq, robot.nv):
            raise NativeCoreError(
                f"{robot.name}: the model read back in C++ has other sizes", "report it"
            )
        self.library = lib
        self.ffi, self.lib = ffi, c
        self.doubles = ffi.typeof("double[]")
        self.buffer = ffi.from_buffer
        self.robot_name = robot.name
        self._out_c, self._out = self.array(robot.nx)
        self._drift_c, self._drift = self.array(1)
        self._held: list[Any] = [None, None]
        self._x_shape = (robot.nx,)

    def array(self, n: int) -> tuple[Any, np.ndarray]:
        """A C array of n doubles and a numpy view of it (results are copied out of it:
        one from_buffer less per call)."""
        c_array = self.ffi.new("double[]", n)
        return c_array, np.frombuffer(self.ffi.buffer(c_array), dtype=np.float64)

    def step(
        self,
        x: np.ndarray,
        u: np.ndarray,
        wrenches: list[tuple[int, np.ndarray]],
        h: float,
        substeps: int,
    ) -> tuple[np.ndarray, float] | None:
        """``substeps`` RK4 steps of h / substeps [s] from ``x`` with ``u`` held and the
        world-axis ``wrenches`` (frame id, 6 numbers) applied: the new state and its
        drift ||F||, or None when a stage's proximal iterations do not converge (or
        x is not a contiguous float64 state; ``u`` must be a checked action)."""
        if type(x) is not np.ndarray or x.dtype is not _F8 or x.shape != self._x_shape:
            return None
        ffi, buf, doubles = self.ffi, self.buffer, self.doubles
        if wrenches:
            frames = ffi.new("int[]", [fid for fid, _ in wrenches])
            values = ffi.new("double[]", np.concatenate([w for _, w in wrenches]).tolist())
        else:
            frames = values = ffi.NULL
        held = self._held
        try:
            if u is not held[0]:  # the buffer reads the array's memory: in-place changes show
                held[1] = buf(doubles, u)
                held[0] = u
            code = self.lib.plq_step(
                self.handle,
                buf(doubles, x),
                held[1],
                len(wrenches),
                frames,
                values,
                h,
                substeps,
                self._out_c,
                self._drift_c,
            )
        except ValueError:  # not C-contiguous
            return None
        if code != OK:
            return None
        return self._out.copy(), float(self._drift[0])

    def __repr__(self) -> str:
        return f"NativeCore({self.robot_name!r}, {self.library.path.name})"


def native_core(
    robot: ParallelRobot, proximal: pin.ProximalSettings, *, required: bool | None = None
) -> NativeCore | None:
    """The native core of ``robot``, or None for the Python path.

    Parameters
    ----------
    robot:
        The robot.
    proximal:
        The proximal settings of its ``constraintDynamics`` calls.
    required:
        True: raise when the core cannot be had; False: None; None (default):
        as :data:`NATIVE_ENV` says (unset: the core if it builds, else None and a
        :class:`~parallel_lqr.errors.NativeCoreWarning`).

    Raises
    ------
    NativeCoreError
        When the core is required and cannot be built or loaded.
    """
    mode = native_mode() if required is None else ("required" if required else "off")
    if mode == "off":
        return None
    try:
        return NativeCore(robot, proximal)
    except NativeCoreError as exc:
        if mode == "required":
            raise
        _warn_once(exc)
        return None


_warned: set[str] = set()


def _warn_once(exc: NativeCoreError) -> None:
    message = f"{exc}; running on the Python path (same results, slower)"
    if message not in _warned:
        _warned.add(message)
        warnings.warn(message, NativeCoreWarning, stacklevel=3)
