"""Robustness campaigns: many seeded trials of test case A or B, and sweeps over a grid.

A campaign is a list of :class:`Trial` records (controller, seed and the swept
option values); each is run by :func:`run_trial`, a pure function of the
record, so its result does not depend on where it runs.  :func:`run_campaign`
submits them to a ``concurrent.futures`` executor and writes each result to a
CSV file as it arrives:

* by default a :class:`~concurrent.futures.ProcessPoolExecutor` over the local
  cores;
* with ``scheduler="tcp://host:8786"`` the executor of a Dask distributed
  client connected to an existing cluster (``dask scheduler`` and ``dask
  worker ADDRESS`` on each machine; the optional extra ``parallel-lqr[dask]``).

Both take the same code path (``submit``, ``as_completed``); Dask does the
scheduling.  Seeds are assigned per trial (``options.seed + i`` at every grid
point), so one process, two local processes and a two-worker cluster give
bit-identical tables.  An interrupted campaign (an exception, SIGINT or
SIGTERM) keeps every finished row; its local worker processes are ended, its
Dask tasks cancelled; ``resume=True`` runs only the trials missing from the
file.  When every trial is in, the file is rewritten in trial order.

Sweeps (``Sweep.parse("mass-scale=0.8:1.2:5")``) are the options of
:class:`~parallel_lqr.hold.HoldOptions` (case A: ``disturbance-max``,
``mass-scale``, ``length-scale``, ``noise``, ``delay``) or of
:class:`~parallel_lqr.track.TrackOptions` (case B: ``disturbance-max``).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import csv
import itertools
import math
import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from parallel_lqr import arguments
from parallel_lqr.errors import ParallelLQRError
from parallel_lqr.files import short
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.joints import unit_label
from parallel_lqr.robot import ParallelRobot, load_robot
from parallel_lqr.track import TrackOptions, track_run
from parallel_lqr.trajectory import Trajectory

__all__ = [
    "HOLD_SWEEPS",
    "TRACK_SWEEPS",
    "CampaignError",
    "CampaignInterrupted",
    "CampaignResult",
    "Sweep",
    "Trial",
    "campaign_trials",
    "hold_campaign",
    "read_table",
    "recovery_map",
    "run_campaign",
    "run_trial",
    "summary",
    "track_campaign",
]

HOLD_SWEEPS: dict[str, str] = {
    "disturbance-max": "max_force",  # pushes ~ U(-F, 0) [N]
    "mass-scale": "mass_scale",  # plant mass error factor
    "length-scale": "length_scale",  # plant length error factor
    "noise": "noise",  # measurement noise on q [rad]
    "delay": "delay",  # control delay [periods]
    # the MuJoCo plant's realism terms (with --plant mujoco), on every joint
    "joint-friction": "mujoco.frictionloss",  # dry friction [N m]
    "armature": "mujoco.armature",  # rotor inertia [kg m^2]
    "joint-damping": "mujoco.damping",  # viscous damping [N m s/rad]
    "actuator-delay": "mujoco.actuator_delay",  # actuator transport delay [s]
}
"""Sweepable options of case A: command-line name -> :class:`HoldOptions` field
(``mujoco.X``: field X of its :class:`~parallel_lqr.mujoco.MujocoOptions`)."""

TRACK_SWEEPS: dict[str, str] = {"disturbance-max": "max_force"}  # |push| <= F [N]
"""Sweepable options of case B: command-line name -> :class:`TrackOptions` field."""

_INTEGER = {"delay"}

_RANGES = {
    "disturbance-max": arguments.force,
    "mass-scale": arguments.scale,
    "length-scale": arguments.scale,
    "noise": arguments.noise,
    "delay": arguments.delay,
}
"""The command line's checks of each sweepable option, applied to LO and HI."""

MAX_SWEEP_COUNT = 1000
"""Most values of one swept option."""

MAX_TRIALS = 10**6
"""Most trials in one campaign, sweeps and controllers included."""


class CampaignError(ParallelLQRError, ValueError):
    """A campaign was asked for something it cannot do, or its file does not match it."""


class CampaignInterrupted(ParallelLQRError):
    """The campaign stopped before every trial was in (a signal); the file keeps the
    finished ones and ``resume=True`` completes it.

    Attributes
    ----------
    path:
        The CSV file.
    done, total:
        Trials in the file, and in the campaign.
    signal_number:
        The signal that stopped it (``signal.SIGINT``, ``signal.SIGTERM``).
    """

    def __init__(self, path: Path, done: int, total: int, signal_number: int) -> None:
        self.path, self.done, self.total = path, done, total
        self.signal_number = signal_number
        name = signal.Signals(signal_number).name
        super().__init__(
            f"{name}: campaign interrupted with {done} of {total} trials written to {path}; "
            "run it again with --resume to complete it"
        )


@dataclass(frozen=True)
class Sweep:
    """One swept option: ``count`` values from ``low`` to ``high`` (inclusive, evenly spaced).

    Attributes
    ----------
    name:
        Command-line name of the option (a key of :data:`HOLD_SWEEPS` or
        :data:`TRACK_SWEEPS`).
    low, high:
        The first and last value [the option's unit].
    count:
        Number of values (at least 1).
    """

    name: str
    low: float
    high: float
    count: int

    @classmethod
    def parse(cls, text: str) -> Sweep:
        """Read ``NAME=LO:HI:N`` (for instance ``mass-scale=0.8:1.2:5``)."""
        name, sep, spec = text.partition("=")
        parts = spec.split(":")
        if not sep or len(parts) != 3:
            raise CampaignError(
                f"--sweep {text!r}: expected NAME=LO:HI:N, for instance mass-scale=0.8:1.2:5"
            )
        try:
            low, high, count_f = float(parts[0]), float(parts[1]), float(parts[2])
        except ValueError:
            raise CampaignError(
                f"--sweep {text!r}: LO, HI and N must be numbers, got {spec!r}"
            ) from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise CampaignError(f"--sweep {text!r}: LO and HI must be finite")
        if count_f != int(count_f) or not 1 <= count_f <= MAX_SWEEP_COUNT:
            raise CampaignError(
                f"--sweep {short(text)}: N must be a whole number >= 1 and <= {MAX_SWEEP_COUNT}, "
                f"got {short(parts[2])}"
            )
        return cls(name.strip(), low, high, int(count_f))

    @property
    def values(self) -> tuple[float, ...]:
        """The swept values, in order."""
        return tuple(float(v) for v in np.linspace(self.low, self.high, self.count))

    def check(self, allowed: Mapping[str, str], case: str) -> None:
        """Raise :class:`CampaignError` unless this sweep is an option of ``case``."""
        if self.name not in allowed:
            raise CampaignError(
                f"--sweep {self.name}: not an option of {case}; sweepable: {', '.join(allowed)}"
            )
        check = _RANGES.get(self.name)
        for value in (self.low, self.high) if check is not None else ():
            try:
                check(
                    str(int(value))
                    if self.name in _INTEGER and value == round(value)
                    else repr(value)
                )
            except argparse.ArgumentTypeError as exc:
                raise CampaignError(f"--sweep {self.name}: {exc}") from None
        if self.name in _INTEGER and any(v != round(v) for v in self.values):
            raise CampaignError(
                f"--sweep {self.name}={self.low:g}:{self.high:g}:{self.count}: {self.name} takes "
                f"whole numbers, and these values are not: {list(self.values)}"
            )


@dataclass(frozen=True)
class Trial:
    """One run of a campaign.

    Attributes
    ----------
    index:
        Position in the campaign (the row order of the final table).
    case:
        ``"hold"`` (test case A) or ``"track"`` (test case B).
    robot:
        Path of the robot description, loaded in the worker.
    controller:
        ``"lqr"`` or ``"ct"``.
    seed:
        Seed of the pushes (and of the measurement noise).
    params:
        ``(sweep name, value)`` pairs applied to the options.
    options:
        The campaign's base options (:class:`HoldOptions` or :class:`TrackOptions`).
    reference:
        Path of the reference trajectory (case B).
    """

    index: int
    case: str
    robot: str
    controller: str
    seed: int
    params: tuple[tuple[str, float], ...]
    options: HoldOptions | TrackOptions
    reference: str | None = None

    def key(self) -> tuple:
        """What identifies the trial in a table: index, controller, seed, swept values."""
        return (self.index, self.controller, self.seed, *(v for _, v in self.params))


def campaign_trials(
    case: str,
    robot: str | Path,
    options: HoldOptions | TrackOptions,
    trials: int,
    sweeps: Sequence[Sweep] = (),
    controllers: Sequence[str] = ("lqr",),
    reference: str | Path | None = None,
) -> list[Trial]:
    """Every trial of a campaign: grid points x controllers x seeds ``options.seed + i``.

    Every grid point sees the same seeds (common random numbers), so the
    differences across the map come from the swept options, not the draws.
    """
    if case not in ("hold", "track"):
        raise CampaignError(f"case must be 'hold' or 'track', got {case!r}")
    if trials < 1:
        raise CampaignError(f"trials must be at least 1, got {trials}")
    allowed = HOLD_SWEEPS if case == "hold" else TRACK_SWEEPS
    names = [s.name for s in sweeps]
    if len(set(names)) != len(names):
        raise CampaignError(f"a sweep is given twice: {', '.join(names)}")
    for s in sweeps:
        s.check(allowed, "test case A (stabilize)" if case == "hold" else "test case B (track)")
        if allowed[s.name].startswith("mujoco.") and getattr(options, "plant", "") != "mujoco":
            raise CampaignError(
                f"--sweep {s.name}: a setting of the MuJoCo plant; add --plant mujoco"
            )
    if case == "track" and reference is None:
        raise CampaignError("a tracking campaign needs its reference trajectory file")
    out = []
    total = trials * len(controllers) * math.prod(s.count for s in sweeps)
    if total > MAX_TRIALS:
        raise CampaignError(
            f"the campaign would run {total} trials (--trials x controllers x sweep values), "
            f"more than {MAX_TRIALS}"
        )
    grid = itertools.product(*(s.values for s in sweeps)) if sweeps else [()]
    for point in grid:
        params = tuple(zip(names, point, strict=True))
        for controller in controllers:
            for i in range(trials):
                out.append(
                    Trial(
                        len(out),
                        case,
                        str(robot),
                        controller,
                        options.seed + i,
                        params,
                        options,
                        None if reference is None else str(reference),
                    )
                )
    return out


# ------------------------------------------------------------------ one trial
_CACHE: dict[tuple, Any] = {}
"""Per process: loaded robots, references and trajectory-LQR gain schedules."""


def _cached(key: tuple, make: Callable[[], Any]) -> Any:
    if key not in _CACHE:
        _CACHE[key] = make()
    return _CACHE[key]


def _report_value(report: Any, name: str) -> Any:
    return report[name] if isinstance(report, Mapping) else getattr(report, name)


def run_trial(trial: Trial) -> dict[str, Any]:
    """Run one trial and return its row (a pure function of the record).

    The BLAS libraries are held to one thread (``threadpoolctl``, when
    installed) so that the figures do not depend on the worker's threads.
    """
    with _one_blas_thread():
        robot: ParallelRobot = _cached(("robot", trial.robot), lambda: load_robot(trial.robot))
        values = dict(trial.params)
        if trial.case == "hold":
            changes = {HOLD_SWEEPS[name]: value for name, value in values.items()}
            if "delay" in changes:
                changes["delay"] = int(round(changes["delay"]))
            nested = {k.split(".", 1)[1]: changes.pop(k) for k in list(changes) if "." in k}
            if nested:
                changes["mujoco"] = replace(trial.options.mujoco, **nested)
            options = replace(
                trial.options, controller=trial.controller, seed=trial.seed, **changes
            )
            report = hold_run(robot, options)
            outcome = {"recovered": bool(_report_value(report, "recovered"))}
        else:
            changes = {TRACK_SWEEPS[name]: value for name, value in values.items()}
            options = replace(trial.options, seed=trial.seed, **changes)
            reference = _cached(
                ("reference", trial.reference),
                lambda: Trajectory.load(Path(str(trial.reference)), robot=robot),
            )
            lqr = None
            if trial.controller == "lqr":
                from_cache = ("lqr", trial.robot, trial.reference, options.rate)
                lqr = _cached(from_cache, lambda: _trajectory_lqr(robot, reference, options.rate))
            options = replace(options, controller=trial.controller)
            report = track_run(robot, reference, options, lqr=lqr)
            outcome = {"tracked": bool(_report_value(report, "tracked"))}
    row: dict[str, Any] = {
        "index": trial.index,
        "controller": trial.controller,
        "seed": trial.seed,
        **values,
        **outcome,
    }
    for name in ("max_error", "final_error", "max_action"):
        row[name] = float(_report_value(report, name))
    summary_ = getattr(report, "estimation", None)
    estimation = None if summary_ is None else summary_["max_estimation_error"]
    if trial.options.sensors is not None:
        row["max_estimation_error"] = "" if estimation is None else float(estimation)
    diverged = _report_value(report, "diverged_at")
    row["diverged_at"] = "" if diverged is None else float(diverged)
    return row


def _trajectory_lqr(robot: ParallelRobot, reference: Trajectory, rate: float) -> Any:
    from parallel_lqr.trajectory_lqr import TrajectoryLQR  # the controllers layer, below this one

    return TrajectoryLQR(robot, reference, rate=rate)  # as track_run builds it


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # nothing to limit with; parallel_lqr set the variables at import
        yield
        return
    with threadpool_limits(limits=1, user_api="blas"):
        yield


# -------------------------------------------------------------------- tables
def _columns(trials: Sequence[Trial]) -> list[str]:
    outcome = "recovered" if trials[0].case == "hold" else "tracked"
    names = [name for name, _ in trials[0].params]
    return [
        "index",
        "controller",
        "seed",
        *names,
        outcome,
        "max_error",
        "final_error",
        "max_action",
        "diverged_at",
        *(["max_estimation_error"] if getattr(trials[0].options, "sensors", None) else []),
    ]


def _format(value: Any) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)  # shortest text that reads back to the same double
    return str(value)


def _line(row: Mapping[str, Any], columns: Sequence[str]) -> str:
    return ",".join(_format(row[c]) for c in columns) + "\n"


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """Read a campaign CSV: one dict per trial, numbers as numbers, flags as bools."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the campaign table ({exc.strerror})") from None
    out = []
    for number, row in enumerate(rows, start=2):
        try:
            out.append({k: _parse(k, v) for k, v in row.items()})
        except (TypeError, ValueError):
            raise CampaignError(f"{path}, line {number}: not a campaign row: {row}") from None
    return out


def _parse(column: str, text: str) -> Any:
    if column == "controller":
        return text
    if column in ("index", "seed"):
        return int(text)
    if column in ("recovered", "tracked"):
        if text not in ("0", "1"):
            raise ValueError(text)
        return text == "1"
    if column in ("diverged_at", "max_estimation_error") and text == "":
        return None
    return float(text)


def _finished(path: Path, columns: list[str], trials: Sequence[Trial]) -> dict[int, str]:
    """The rows already in ``path`` (index -> line), checked against the campaign."""
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):  # a row cut by a hard kill: drop it
        text = text[: text.rfind("\n") + 1]
    lines = text.splitlines(keepends=True)
    if not lines:
        return {}
    header = lines[0].rstrip("\n").split(",")
    if header != columns:
        raise CampaignError(
            f"{path}: its columns {header} are not those of this campaign {columns}; "
            "resume it with the options it was started with, or write to another --out"
        )
    done: dict[int, str] = {}
    for number, line in enumerate(lines[1:], start=2):
        cells = line.rstrip("\n").split(",")
        try:
            row = {c: _parse(c, v) for c, v in zip(columns, cells, strict=True)}
            trial = trials[row["index"]]
        except (ValueError, IndexError):
            raise CampaignError(f"{path}, line {number}: not a row of this campaign") from None
        expected = dict(zip(columns, trial.key(), strict=False))
        if any(row[c] != v for c, v in expected.items()):
            raise CampaignError(
                f"{path}, line {number}: trial {row['index']} does not match this campaign "
                f"(expected {expected}); resume it with the options it was started with"
            )
        done[row["index"]] = line
    return done


def _write_sorted(path: Path, columns: list[str], lines: Mapping[int, str]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", encoding="utf-8", newline="") as f:
        f.write(",".join(columns) + "\n")
        for index in sorted(lines):
            f.write(lines[index])
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


# ------------------------------------------------------------------- running
@dataclass
class CampaignResult:
    """The outcome of :func:`run_campaign`.

    Attributes
    ----------
    path:
        The CSV file (one row per trial, in trial order).
    rows:
        The rows, as :func:`read_table` reads them.
    trials:
        The campaign's trials.
    ran:
        Trials run by this call (the others were in the file already).
    """

    path: Path
    rows: list[dict[str, Any]]
    trials: list[Trial] = field(repr=False)
    ran: int = 0


def _ignore_interrupts() -> None:
    """Worker initialiser: the parent decides what an interrupt ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class _Stop(BaseException):
    def __init__(self, signal_number: int) -> None:
        self.signal_number = signal_number


@contextlib.contextmanager
def _signals_raise() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`_Stop` in the main thread while the campaign runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(number: int, _frame: Any) -> None:
        raise _Stop(number)

    saved = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h)


def _local_executor(workers: int | None) -> tuple[cf.Executor, Callable[[], None]]:
    before = set(multiprocessing.active_children())
    pool = cf.ProcessPoolExecutor(
        max_workers=workers or os.cpu_count() or 1, initializer=_ignore_interrupts
    )

    def stop() -> None:
        pool.shutdown(wait=False, cancel_futures=True)
        for child in set(multiprocessing.active_children()) - before:
            child.terminate()
        for child in set(multiprocessing.active_children()) - before:
            child.join(5.0)
            if child.is_alive():
                child.kill()
                child.join()

    return pool, stop


def _dask_executor(address: str) -> tuple[cf.Executor, Callable[[], None]]:
    try:
        from distributed import Client
    except ImportError:
        raise CampaignError(
            "--scheduler needs Dask distributed: pip install 'parallel-lqr[dask]'"
        ) from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise CampaignError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    executor = client.get_executor(pure=False)

    def stop() -> None:
        executor.shutdown(wait=False)  # cancels what has not finished
        client.close()

    return executor, stop


def run_campaign(
    trials: Sequence[Trial],
    path: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = False,
) -> CampaignResult:
    """Run ``trials``, writing each row to the CSV ``path`` as it arrives.

    Parameters
    ----------
    trials:
        From :func:`campaign_trials`.
    path:
        The CSV file.  It must not exist unless ``resume`` is set.
    scheduler:
        Address of a Dask distributed scheduler (``tcp://host:8786``); None
        runs on local processes.
    workers:
        Local processes (default: the number of cores); 1 runs in this
        process.  Ignored with a scheduler.
    resume:
        Complete the campaign in ``path``: only the trials missing from it run.
    progress:
        Show a progress bar.

    Raises
    ------
    CampaignInterrupted
        On SIGINT or SIGTERM, after the finished rows are safe and the
        workers are stopped.
    """
    if not trials:
        raise CampaignError("the campaign has no trials")
    trials = list(trials)
    path = Path(path)
    columns = _columns(trials)
    if path.exists() and not resume:
        raise CampaignError(
            f"{path} exists: pass --resume to complete that campaign, or choose another --out"
        )
    done = _finished(path, columns, trials) if path.exists() else {}
    todo = [t for t in trials if t.index not in done]
    path.parent.mkdir(parents=True, exist_ok=True)
    _write_sorted(path, columns, done)  # header, and no partial line left from a hard kill
    lines = dict(done)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(trials), initial=len(done), unit="trial")
    try:
        with path.open("a", encoding="utf-8", newline="") as out, _signals_raise():

            def record(row: dict[str, Any]) -> None:
                line = _line(row, columns)
                out.write(line)
                out.flush()
                os.fsync(out.fileno())
                lines[row["index"]] = line
                if bar is not None:
                    bar.update(1)

            try:
                _run(todo, record, scheduler, workers)
            except _Stop as stop:
                raise CampaignInterrupted(
                    path, len(lines), len(trials), stop.signal_number
                ) from None
    finally:
        if bar is not None:
            bar.close()
    _write_sorted(path, columns, lines)
    return CampaignResult(path, read_table(path), trials, len(todo))


def _run(
    todo: Sequence[Trial],
    record: Callable[[dict[str, Any]], None],
    scheduler: str | None,
    workers: int | None,
) -> None:
    if not todo:
        return
    if scheduler is None and (workers == 1 or len(todo) == 1):
        for trial in todo:
            record(run_trial(trial))
        return
    executor, stop = _dask_executor(scheduler) if scheduler else _local_executor(workers)
    try:
        futures = [executor.submit(run_trial, t) for t in todo]
        for future in cf.as_completed(futures):
            record(future.result())
    finally:
        stop()


# ------------------------------------------------------------------ summaries
def recovery_map(
    rows: Sequence[Mapping[str, Any]], sweeps: Sequence[Sweep], controller: str = "lqr"
) -> tuple[list[tuple[float, ...]], np.ndarray]:
    """Success rate (recovered or tracked) at each grid point, for one controller.

    Returns the swept values per axis and an array of shape ``(n_1, n_2, ...)``
    indexed like them (NaN where no trial of the point is in ``rows``).
    """
    axes = [s.values for s in sweeps]
    shape = tuple(len(a) for a in axes)
    hits, counts = np.zeros(shape), np.zeros(shape)
    lookup = [{v: i for i, v in enumerate(a)} for a in axes]
    for row in rows:
        if row["controller"] != controller:
            continue
        index = tuple(lookup[k][row[s.name]] for k, s in enumerate(sweeps))
        ok = row.get("recovered", row.get("tracked"))
        hits[index] += bool(ok)
        counts[index] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        return axes, np.where(counts > 0, hits / np.maximum(counts, 1), np.nan)


def summary_units(robot: ParallelRobot) -> dict[str, str]:
    """The units of a campaign's errors and actions, by the robot's joint types.

    A row's ``max_error`` and ``final_error`` are the largest joint error
    (rad for revolute and ball joints, m for prismatic ones), ``max_action`` the
    largest action (N m or N): ``rad | m`` when the joints mix both.
    """
    return {
        "error": unit_label(robot.velocity_units("position")),
        "action": unit_label(robot.actuator_units),
    }


def summary(
    rows: Sequence[Mapping[str, Any]],
    controller: str = "lqr",
    units: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """Success rate, peak-error quantiles, largest action and failed seeds of one controller.

    ``units`` (:func:`summary_units`) is copied into the summary, which then
    says in what its errors and actions are.
    """
    mine = [r for r in rows if r["controller"] == controller]
    if not mine:
        return {"trials": 0}
    key = "recovered" if "recovered" in mine[0] else "tracked"
    peaks = np.array([r["max_error"] for r in mine])
    rate = float(np.mean([r[key] for r in mine]))
    return {
        "trials": len(mine),
        "recovery_rate" if key == "recovered" else "success_rate": rate,
        "max_error": {
            "median": float(np.median(peaks)),
            "p95": float(np.percentile(peaks, 95)),
            "max": float(peaks.max()),
        },
        "max_action": float(max(r["max_action"] for r in mine)),
        "failed_seeds": sorted({r["seed"] for r in mine if not r[key]}),
        **({"units": dict(units)} if units is not None else {}),
    }


def hold_campaign(
    robot_path: str | Path,
    options: HoldOptions,
    trials: int,
    *,
    sweeps: Sequence[Sweep] = (),
    path: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = False,
) -> dict[str, Any]:
    """Test case A over ``trials`` seeds (options.seed, +1, ...) at each grid point.

    Returns the :func:`summary` of ``options.controller`` with the table's
    ``csv`` path (a temporary file is used, and removed, when ``path`` is None).
    """
    cases = campaign_trials("hold", robot_path, options, trials, sweeps, (options.controller,))
    with _table_path(path) as table:
        result = run_campaign(
            cases, table, scheduler=scheduler, workers=workers, resume=resume, progress=progress
        )
        out = summary(result.rows, options.controller, summary_units(load_robot(robot_path)))
    if path is not None:
        out["csv"] = str(result.path)
    return out


def track_campaign(
    robot_path: str | Path,
    reference: str | Path,
    controllers: Sequence[str],
    options: TrackOptions,
    trials: int,
    *,
    sweeps: Sequence[Sweep] = (),
    path: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = False,
) -> dict[str, Any]:
    """Test case B over ``trials`` seeded push sequences: each controller's summary."""
    cases = campaign_trials(
        "track", robot_path, options, trials, sweeps, tuple(controllers), reference
    )
    with _table_path(path) as table:
        result = run_campaign(
            cases, table, scheduler=scheduler, workers=workers, resume=resume, progress=progress
        )
        units = summary_units(load_robot(robot_path))
        out: dict[str, Any] = {name: summary(result.rows, name, units) for name in controllers}
    if path is not None:
        out["csv"] = str(result.path)
    return out


@contextlib.contextmanager
def _table_path(path: str | Path | None) -> Iterator[Path]:
    if path is not None:
        yield Path(path)
        return
    import tempfile

    with tempfile.TemporaryDirectory(prefix="parallel-lqr-campaign-") as tmp:
        yield Path(tmp) / "campaign.csv"
