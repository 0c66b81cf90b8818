"""Command line: ``parallel-lqr`` (also ``python -m parallel_lqr``).

A thin layer over the Python API.  Every error ends as one line on standard
error and exit status 2, never as a traceback: the package's own errors, and
``OSError``, ``ValueError`` (``LinAlgError`` included), ``ArithmeticError``,
``MemoryError`` and ``RecursionError`` from below.  Within a command, no input
file is ever written over (:func:`parallel_lqr.files.command_scope`), and JSON
output is strict (``null`` for non-finite values).

Modules: :mod:`~parallel_lqr.cli.parser` (the argument parser, every option and
its checks), :mod:`~parallel_lqr.cli.runs` (check, stabilize, track and their
campaigns), :mod:`~parallel_lqr.cli.plans` (plan, singularities, the reference a
command uses), :mod:`~parallel_lqr.cli.tools` (robots, export, view, bench,
demo) and :mod:`~parallel_lqr.cli.output` (how numbers are printed).
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

from parallel_lqr.cli.parser import MAX_MESSAGE, make_parser
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.files import command_scope

_ERRORS = (
    ParallelLQRError,
    OSError,
    ValueError,
    ArithmeticError,
    MemoryError,
    RecursionError,
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = make_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a bad argument (one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    with command_scope(), warnings.catch_warnings(), _stop_signals():
        warnings.showwarning = _show_warning
        try:
            status = int(args.func(args) or 0)
            sys.stdout.flush()  # a reader that went away shows here, not at exit
            return status
        except BrokenPipeError:
            return _closed_pipe()
        except _ERRORS as exc:
            print(error_line(exc), file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:
            print(f"parallel-lqr: interrupted{_kept(exc)}", file=sys.stderr)
            return 130
        except Stopped as exc:
            print(f"parallel-lqr: stopped by {exc.name}{_kept(exc)}", file=sys.stderr)
            return 128 + exc.signum


def _closed_pipe() -> int:
    """Standard output's reader went away (``| head``, ``| grep -q``): stop quietly with
    the status of a process ended by SIGPIPE, as other Unix tools do."""
    with contextlib.suppress(OSError, ValueError):  # no second error flushing at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 128 + signal.SIGPIPE


def _kept(exc: BaseException) -> str:
    res, files = getattr(exc, "kept", (None, []))
    if not files:
        return ""
    return f"; kept the run up to t = {res.times[-1]:.4g} s in {', '.join(map(str, files))}"


class Stopped(BaseException):
    """SIGTERM or SIGHUP arrived: unwinds like Ctrl-C, so every ``finally`` runs
    (viewers stop their servers, pools their workers) before the command exits."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.name = signal.Signals(signum).name
        super().__init__(self.name)


@contextlib.contextmanager
def _stop_signals() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into :class:`Stopped` while a command runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum: int, _frame: Any) -> None:
        for sig in previous:  # a second signal ends the process at once
            signal.signal(sig, signal.SIG_DFL)
        raise Stopped(signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def error_line(exc: BaseException) -> str:
    """One line of at most :data:`MAX_MESSAGE` characters for an error."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if not isinstance(exc, ParallelLQRError):
        text = f"{type(exc).__name__}: {text}"
    line = f"parallel-lqr: error: {text}"
    return line if len(line) <= MAX_MESSAGE else line[: MAX_MESSAGE - 3] + "..."


def _show_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
    text = " ".join(str(message).split())
    print(f"parallel-lqr: warning: {text}"[:MAX_MESSAGE], file=sys.stderr)
