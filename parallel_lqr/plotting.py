"""Figures in the style of the paper (matplotlib, no display needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from parallel_lqr.files import write_file

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from parallel_lqr.simulation import Disturbance, SimulationResult


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def shade_disturbances(ax, disturbances: Sequence[Disturbance]) -> None:
    for d in disturbances:
        ax.axvspan(d.start, d.start + d.duration, color="0.85", zorder=0, lw=0)


def _units_of(result: SimulationResult, n: int, attr: str, default: str) -> tuple[str, ...]:
    units = tuple(getattr(result, attr, ()) or ())
    return units if len(units) == n else (default,) * n


def _axis_label(quantity: str, units: Sequence[str]) -> str:
    """``joint error [rad]``, or ``joint error [rad | m]`` with mixed units."""
    return f"{quantity} [{' | '.join(dict.fromkeys(units))}]"


def _line_label(name: str, unit: str, mixed: bool) -> str:
    return f"{name} [{unit}]" if mixed else name


def plot_errors(
    result: SimulationResult,
    x_ref: np.ndarray,
    *,
    title: str = "",
    action_panel: bool = True,
    effort_limit: np.ndarray | None = None,
) -> Figure:
    """Fig. 5 style: each joint's error over time, grey bands where a force acts.

    Axes carry the joints' units (rad for revolute, m for prismatic joints;
    N m and N for the actions); with mixed units each line names its own.
    Each joint keeps its colour in both panels (an actuator takes its joint's).
    ``effort_limit`` [N m or N], one per actuator, is drawn as dashed lines at
    +-limit; where the controller asked for more than it got (saturation), the
    request is drawn dotted and its peak named in the legend, the axis staying
    on the applied actions.
    """
    plt = _pyplot()
    rows = 2 if action_panel else 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 3.2 * rows), sharex=True, squeeze=False)
    ax = axes[0, 0]
    nq = len(result.joint_names)
    err = result.states[:, :nq] - np.asarray(x_ref)[:nq]
    shade_disturbances(ax, result.disturbances)
    q_units = _units_of(result, nq, "joint_units", "rad")
    mixed = len(set(q_units)) > 1
    colors = joint_colors(nq)
    for i, name in enumerate(result.joint_names):
        label = _line_label(name, q_units[i], mixed)
        ax.plot(result.times, err[:, i], lw=1.2, color=colors[i], label=label)
    ax.set_ylabel(_axis_label("joint error", q_units))
    ax.legend(loc="upper right", ncol=nq, fontsize=8)
    ax.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    if action_panel:
        ax2 = axes[1, 0]
        shade_disturbances(ax2, result.disturbances)
        u_units = _units_of(result, len(result.actuated_names), "actuator_units", "N m")
        u_mixed = len(set(u_units)) > 1
        names = list(result.joint_names)
        top = float(np.abs(result.actions).max(initial=0.0))
        for i, name in enumerate(result.actuated_names):
            color = colors[names.index(name)] if name in names else None
            label = _line_label(f"u {name}", u_units[i], u_mixed)
            ax2.plot(result.times, result.actions[:, i], lw=1.2, color=color, label=label)
            asked = np.asarray(result.commanded)[:, i] if result.commanded.size else None
            if asked is not None and np.abs(asked - result.actions[:, i]).max() > 1e-9:
                peak = float(np.abs(asked).max())
                ax2.plot(
                    result.times, asked, ":", lw=1.0, color=color,
                    label=f"u {name} requested (peak {peak:.2g})",
                )  # fmt: skip
            if effort_limit is not None and np.isfinite(effort_limit[i]):
                for sign in (1.0, -1.0):
                    ax2.axhline(
                        sign * effort_limit[i], color=color, lw=0.9, ls="--",
                        label=f"effort limit {name}" if sign > 0 else None,
                    )  # fmt: skip
                top = max(top, float(effort_limit[i]))
        if top > 0:
            ax2.set_ylim(-1.15 * top, 1.15 * top)
        ax2.set_ylabel(_axis_label("action", u_units))
        ax2.legend(loc="upper right", fontsize=8)
        ax2.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_tracking(
    results: dict[str, SimulationResult],
    reference_times: np.ndarray,
    reference_states: np.ndarray,
    crossings: Sequence[float] = (),
) -> Figure:
    """Fig. 7 style: actual (solid) and reference (dashed) angles per controller."""
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(results), 1, figsize=(9, 3.4 * len(results)), sharex=True, squeeze=False
    )
    for ax, (label, res) in zip(axes[:, 0], results.items(), strict=True):
        shade_disturbances(ax, res.disturbances)
        nq = len(res.joint_names)
        q_units = _units_of(res, nq, "joint_units", "rad")
        mixed = len(set(q_units)) > 1
        for i, name in enumerate(res.joint_names):
            label = _line_label(name, q_units[i], mixed)
            (line,) = ax.plot(res.times, res.states[:, i], lw=1.3, label=label)
            ax.plot(reference_times, reference_states[:, i], "--", color=line.get_color(), lw=1)
        for t in crossings:
            ax.axvline(t, color="k", lw=1.2)
        if res.diverged_at is not None:
            ax.axvline(res.diverged_at, color="r", lw=1, ls=":")
        ax.set_ylabel(_axis_label("joint position", q_units))
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", ncol=nq, fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_estimates(
    results: dict[str, SimulationResult], x_ref: np.ndarray, *, limit: float | None = None
) -> Figure:
    """Fig. 5 style for output feedback: each joint's error, the truth solid and the
    estimate the controller saw dashed, one panel per run; grey bands where a force acts.

    ``limit`` clips the vertical axis [rad] (a lost estimate would flatten the rest).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(
        len(results), 1, figsize=(9, 3.2 * len(results)), sharex=True, squeeze=False
    )
    for ax, (label, res) in zip(axes[:, 0], results.items(), strict=True):
        shade_disturbances(ax, res.disturbances)
        nq = len(res.joint_names)
        ref = np.asarray(x_ref)[:nq]
        for i, name in enumerate(res.joint_names):
            (line,) = ax.plot(res.times, res.states[:, i] - ref[i], lw=1.2, label=name)
            if res.estimates is not None:
                ax.plot(res.times, res.estimates[:, i] - ref[i], "--", color=line.get_color(), lw=1)
        if res.diverged_at is not None:
            ax.axvline(res.diverged_at, color="r", lw=1, ls=":")
        if limit is not None:
            ax.set_ylim(-limit, limit)
        ax.set_ylabel("joint error [rad]")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", ncol=nq, fontsize=8)
    axes[-1, 0].set_xlabel("time [s] (solid: truth, dashed: estimate)")
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, stem: str | Path) -> list[Path]:
    """Save as PNG and SVG next to each other; returns both paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    write_file(paths[0], lambda f: fig.savefig(f, format="png", dpi=120), "figure")
    write_file(paths[1], lambda f: fig.savefig(f, format="svg"), "figure")
    _pyplot().close(fig)
    return paths


def plot_recovery_map(
    axes: Sequence[Sequence[float]],
    rates: np.ndarray,
    names: Sequence[str],
    *,
    title: str = "",
    trials: int | None = None,
) -> Figure:
    """Robustness map: the recovery rate over a grid of one or two swept options.

    ``axes`` and ``rates`` are those of
    :func:`parallel_lqr.campaigns.recovery_map`; the first sweep runs along x,
    the second along y.  With more than two sweeps the others are averaged
    over (the title says so).  Each cell is annotated with its rate.
    """
    plt = _pyplot()
    rates = np.asarray(rates, dtype=float)
    if rates.ndim > 2:
        rates = np.nanmean(rates, axis=tuple(range(2, rates.ndim)))
        title = f"{title} (mean over {', '.join(names[2:])})".strip()
    grid = rates.reshape(len(axes[0]), -1).T  # rows: second sweep (or one row)
    xs = list(axes[0])
    ys = list(axes[1]) if len(axes) > 1 else [0.0]
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(xs), 1.6 + 0.7 * len(ys)))
    image = ax.imshow(grid, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, f"{grid[i, j]:.0%}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
    ax.set_xlabel(names[0])
    if len(axes) > 1:
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_ylabel(names[1])
    else:
        ax.set_yticks([])
    per = "" if trials is None else f", {trials} seeds per cell"
    ax.set_title(f"{title}\nrecovery rate{per}".strip(), fontsize=9)
    fig.colorbar(image, ax=ax, label="recovery rate")
    fig.tight_layout()
    return fig


def joint_colors(n: int) -> list:
    """One colour per joint, the same in every panel and figure (matplotlib's tab10/tab20)."""
    plt = _pyplot()
    cmap = plt.get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(i % cmap.N) for i in range(n)]


def plot_case_b(
    results: dict[str, SimulationResult],
    reference_times: np.ndarray,
    reference_states: np.ndarray,
    errors: dict[str, np.ndarray],
    crossings: Sequence[float] = (),
    effort_limit: np.ndarray | None = None,
) -> Figure:
    """Case B in the style of the paper's Fig. 7, with the tracking error and the torques.

    One panel of joint positions (solid) against the reference (dashed) per
    controller; then, for all controllers on shared log axes, the tracking
    error max_i |q_i - q_ref,i| and the largest actuator effort max_j |u_j|,
    so that computed torque's blow-up at a forward singularity shows.  Black
    lines mark the reference's singularity crossings, grey bands the pushes,
    red dotted lines where a run diverged; all of them are in the legends.

    Parameters
    ----------
    results:
        Label -> simulation record of each controller.
    reference_times, reference_states:
        The reference [s], (N, nx).
    errors:
        Label -> largest joint error at each of the record's times [rad or m].
    crossings:
        Singularity crossings of the reference [s].
    effort_limit:
        The actuators' effort limits [N m or N], drawn on the effort panel.
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    plt = _pyplot()
    n = len(results)
    fig, axes = plt.subplots(
        n + 2,
        1,
        figsize=(9, 2.9 * (n + 2)),
        sharex=True,
        squeeze=False,
        gridspec_kw={"height_ratios": [1.2] * n + [1.0, 1.0]},
    )
    axes = axes[:, 0]
    first = next(iter(results.values()))
    colors = joint_colors(len(first.joint_names))
    styles = ["-", "-.", ":", "--"]
    controller_colors = ["tab:blue", "tab:red", "tab:green", "tab:purple"]

    def marks(ax, res: SimulationResult) -> None:
        shade_disturbances(ax, res.disturbances)
        for t in crossings:
            ax.axvline(t, color="k", lw=1.2)
        if res.diverged_at is not None:
            ax.axvline(res.diverged_at, color="r", lw=1.2, ls=":")

    keys = [
        Line2D([], [], color="0.3", ls="--", lw=1, label="reference"),
        Line2D([], [], color="k", lw=1.2, label="singularity crossing"),
        Patch(color="0.85", label="push"),
    ]
    diverged = any(r.diverged_at is not None for r in results.values())
    if diverged:
        keys.append(Line2D([], [], color="r", lw=1.2, ls=":", label="diverged"))
    q_units = _units_of(first, len(first.joint_names), "joint_units", "rad")
    u_units = _units_of(first, len(first.actuated_names), "actuator_units", "N m")
    mixed = len(set(q_units)) > 1
    for ax, (label, res) in zip(axes[:n], results.items(), strict=True):
        marks(ax, res)
        lines = []
        for i, name in enumerate(res.joint_names):
            text = _line_label(name, q_units[i], mixed)
            (line,) = ax.plot(res.times, res.states[:, i], lw=1.3, color=colors[i], label=text)
            ax.plot(reference_times, reference_states[:, i], "--", color=colors[i], lw=1)
            lines.append(line)
        ax.set_ylabel(_axis_label("joint position", q_units))
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend(handles=lines + keys, loc="upper left", ncol=4, fontsize=7)
    ax_err, ax_u = axes[n], axes[n + 1]
    for k, (label, res) in enumerate(results.items()):
        color, style = controller_colors[k % 4], styles[k % 4]
        marks(ax_err, res)
        marks(ax_u, res)
        err = np.maximum(np.asarray(errors[label], dtype=float), 1e-9)
        ax_err.semilogy(res.times[: err.size], err, color=color, ls=style, lw=1.2, label=label)
        effort = np.maximum(np.abs(res.commanded).max(axis=1), 1e-12)
        ax_u.semilogy(res.times[: effort.size], effort, color=color, ls=style, lw=1.2, label=label)
    if effort_limit is not None and np.all(np.isfinite(effort_limit)):
        ax_u.axhline(float(np.min(effort_limit)), color="0.4", lw=1, ls="--")
        keys_u = [Line2D([], [], color="0.4", lw=1, ls="--", label="effort limit")]
    else:
        keys_u = []
    ax_err.set_ylabel(_axis_label("tracking error\nmax |q - q_ref|", q_units))
    ax_u.set_ylabel(_axis_label("requested effort\nmax |u|", u_units))
    for ax, extra in ((ax_err, []), (ax_u, keys_u)):
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + extra + keys[1:], loc="upper left", ncol=3, fontsize=7)
        ax.grid(alpha=0.3, which="both")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig
