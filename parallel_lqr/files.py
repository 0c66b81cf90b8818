"""Safe reads and writes: regular files only, size caps, atomic replacement.

Every file the package reads from a user (robot descriptions, URDFs,
trajectories, simulation records) goes through :func:`read_bytes` /
:func:`read_text` / :func:`check_readable`, and every file it writes goes
through :func:`write_file`:

* only regular files are read, with a size cap checked before reading
  (``/dev/zero`` and FIFOs are refused at once, without blocking);
* writes go to a temporary file in the target folder, then ``os.replace``,
  so a crash never leaves half a file and a symlink planted at the target is
  replaced, not followed;
* inside :func:`command_scope` (what the command line uses) every file read is
  remembered, and writing over one of them is refused: a command never
  destroys its own input.

Values quoted in messages are cut short with :func:`short`.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import reprlib
import stat
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from parallel_lqr.errors import FileError

MAX_TEXT_BYTES = 16 * 2**20
"""Largest description or URDF file read [bytes]."""

MAX_DATA_BYTES = 512 * 2**20
"""Largest trajectory or record file read, and largest inflated npz [bytes]."""

_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlist = 6
_REPR.maxdict = 4
_REPR.maxlevel = 2
_REPR.maxlong = 40

_inputs: contextvars.ContextVar[dict[tuple[int, int], Path] | None] = contextvars.ContextVar(
    "parallel_lqr_inputs", default=None
)


def short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to about ``limit`` characters (for error messages)."""
    try:
        if limit == _REPR.maxstring:
            return _REPR.repr(value)
        cut = reprlib.Repr()
        cut.maxstring = cut.maxother = cut.maxlong = limit
        cut.maxlist, cut.maxdict, cut.maxlevel = 6, 4, 2
        return cut.repr(value)
    except Exception:  # a repr that fails must not hide the real error
        return f"<{type(value).__name__}>"


@contextlib.contextmanager
def command_scope() -> Iterator[None]:
    """Within this block, files read are protected from being written over."""
    token = _inputs.set({})
    try:
        yield
    finally:
        _inputs.reset(token)


def protect(path: str | Path) -> None:
    """Remember ``path`` as an input of the current command (no-op outside a scope)."""
    seen = _inputs.get()
    if seen is None:
        return
    with contextlib.suppress(OSError):
        st = os.stat(path)
        seen[(st.st_dev, st.st_ino)] = Path(path)


def _special(what: str) -> str:
    kind = "" if what == "file" else f" as {what}"
    return f"expected a regular file{kind}, got a special file (a device, FIFO or socket)"


def _regular_stat(path: Path, what: str, limit: int) -> os.stat_result:
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise FileError(path, "file not found") from None
    except OSError as exc:
        raise FileError(path, f"cannot read the {what} ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise FileError(path, f"expected a {what}, got a folder")
    if not stat.S_ISREG(st.st_mode):
        raise FileError(path, _special(what))
    if st.st_size > limit:
        raise FileError(path, f"{what} is {st.st_size} bytes, more than the limit of {limit} bytes")
    return st


def check_readable(path: str | Path, what: str = "file", limit: int = MAX_DATA_BYTES) -> Path:
    """Check that ``path`` is a regular file of at most ``limit`` bytes; protect it.

    For readers that open the file themselves (``numpy.load``).

    Raises
    ------
    FileError
        Missing, a folder, a special file (device, FIFO, socket) or too large.
    """
    path = Path(path)
    _regular_stat(path, what, limit)
    protect(path)
    return path


def read_bytes(path: str | Path, what: str = "file", limit: int = MAX_TEXT_BYTES) -> bytes:
    """The contents of a regular file of at most ``limit`` bytes.

    The file is opened non-blocking and checked again after opening, so a FIFO
    swapped in after the first check cannot hang the read.

    Raises
    ------
    FileError
        Missing, unreadable, a folder, a special file, or too large.
    """
    path = Path(path)
    _regular_stat(path, what, limit)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise FileError(path, f"cannot read the {what} ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise FileError(path, _special(what))
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise FileError(path, f"cannot read the {what} ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if len(data) > limit:
        raise FileError(path, f"{what} is larger than the limit of {limit} bytes")
    protect(path)
    return data


def read_text(path: str | Path, what: str = "file", limit: int = MAX_TEXT_BYTES) -> str:
    """:func:`read_bytes` decoded as UTF-8 (errors name the file)."""
    data = read_bytes(path, what, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FileError(
            Path(path), f"cannot read the {what} (not UTF-8 text at byte {exc.start})"
        ) from None


def json_ready(value: Any) -> Any:
    """``value`` with non-finite floats as ``None`` and numpy values as Python ones."""
    import math

    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, str | bytes):
        return json_ready(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


def json_text(value: Any, indent: int | None = None) -> str:
    """Strict JSON (``null`` for NaN and infinities), always parseable."""
    import json

    return json.dumps(json_ready(value), indent=indent, allow_nan=False)


def check_output(path: str | Path, what: str = "output file") -> Path:
    """Check, before any long work, that ``path`` can be written.

    Refuses an input of the current command, a folder, a special file, and a
    folder that does not exist or is not writable.
    """
    path = Path(path)
    if str(path) == "" or path.name in ("", ".", ".."):
        raise FileError(path, f"expected a file name for the {what}")
    parent = path.parent
    if not parent.is_dir():
        raise FileError(path, f"cannot write the {what}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise FileError(path, f"cannot write the {what}: folder {parent} is not writable")
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    except OSError as exc:
        raise FileError(path, f"cannot write the {what} ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise FileError(path, f"cannot write the {what}: it is a folder")
    if not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise FileError(path, f"cannot write the {what}: it is a special file")
    _refuse_input(path, what)
    return path


def _refuse_input(path: Path, what: str) -> None:
    seen = _inputs.get()
    if not seen:
        return
    try:
        st = os.stat(path)  # follows a symlink: writing the link's target is what to avoid
    except OSError:
        return
    source = seen.get((st.st_dev, st.st_ino))
    if source is not None:
        raise FileError(
            path, f"refusing to write the {what} over an input of this command ({source})"
        )


def check_out_dir(path: str | Path) -> Path:
    """Create the output folder ``path`` if needed; refuse a file or an unwritable folder."""
    path = Path(path)
    if path.is_symlink() and not path.is_dir():
        raise FileError(path, "--out is a symlink that does not point to a folder")
    if path.exists() and not path.is_dir():
        raise FileError(path, "--out names an existing file; expected a folder (new or existing)")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileError(path, f"cannot create the output folder ({exc.strerror or exc})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise FileError(path, "the output folder is not writable")
    return path


def write_file(
    path: str | Path,
    content: str | bytes | Callable[[IO[bytes]], Any],
    what: str = "output file",
) -> Path:
    """Write ``path`` through a temporary file in its folder and ``os.replace``.

    Parameters
    ----------
    path:
        Target file.  A symlink there is replaced by the new file, never followed.
    content:
        Text (UTF-8), bytes, or a function that writes to a binary file object.
    what:
        What the file is, for messages.

    Raises
    ------
    FileError
        The target is an input of the current command, a folder, or cannot be
        written.
    """
    path = check_output(path, what)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            if isinstance(content, str):
                f.write(content.encode("utf-8"))
            elif isinstance(content, bytes):
                f.write(content)
            else:
                content(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise FileError(path, f"cannot write the {what} ({exc.strerror or exc})") from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_npz(path: str | Path, what: str = "npz file", limit: int = MAX_DATA_BYTES) -> dict:
    """The arrays of a ``.npz`` archive, checked before anything is inflated.

    The archive must be a zip of ``.npy`` members; each member's declared size
    and its array header (shape, dtype) are read first, and the total must stay
    under ``limit`` bytes.  Object arrays (pickles) are refused.

    Returns
    -------
    dict
        Member name (without ``.npy``) to array.

    Raises
    ------
    FileError
        Not a regular file, not a zip archive (e.g. a ``.npy`` renamed), a
        member that is not an array, or too large once inflated.
    """
    import zipfile

    import numpy as np

    path = check_readable(path, what, limit)
    try:
        archive = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError, ValueError) as exc:
        with contextlib.suppress(OSError):
            with open(path, "rb", buffering=0) as f:
                if f.read(6) == b"\x93NUMPY":
                    raise FileError(
                        path, f"not a {what}: a single .npy array, not an .npz archive"
                    ) from None
        raise FileError(
            path, f"not a {what} (an .npz archive was expected): {short(str(exc))[1:-1]}"
        ) from None
    out: dict[str, Any] = {}
    with archive:
        infos = archive.infolist()
        if sum(i.file_size for i in infos) > limit:
            raise FileError(path, f"{what} inflates to more than {limit} bytes")
        total = 0
        for info in infos:
            name = info.filename
            if not name.endswith(".npy"):
                raise FileError(path, f"{what} member {short(name)} is not a .npy array")
            try:
                with archive.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    read_header = (
                        np.lib.format.read_array_header_1_0
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0
                    )
                    shape, _, dtype = read_header(member)
                    if dtype.hasobject:
                        raise FileError(path, f"{what} member {short(name)} holds Python objects")
                    nbytes = int(np.prod(shape, dtype=np.float64)) * dtype.itemsize
                    total += nbytes
                    if nbytes > info.file_size or total > limit:
                        raise FileError(
                            path,
                            f"{what} member {short(name)} declares {nbytes} bytes, more "
                            f"than it holds or than the limit of {limit} bytes",
                        )
                with archive.open(info) as member:
                    out[name[:-4]] = np.lib.format.read_array(member, allow_pickle=False)
            except FileError:
                raise
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, RuntimeError) as exc:
                raise FileError(
                    path,
                    f"{what} member {short(name)} is not a valid array ({short(str(exc))[1:-1]})",
                ) from None
    return out
