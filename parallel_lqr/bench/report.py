"""Text report and scaling plot of :func:`~parallel_lqr.bench.runner.run_benchmarks` output."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from parallel_lqr.bench.scaling import SCALING_SERIES

__all__ = ["format_report", "plot_scaling"]


def _fmt(seconds: float | None) -> str:
    if seconds is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6)):
        if abs(seconds) >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds * 1e9:.3g} ns"


def _fmt_t(stats: Mapping[str, Any] | None) -> str:
    if not stats:
        return "-"
    return (
        f"{_fmt(stats['median_s'])} [{_fmt(stats['min_s'])} .. {_fmt(stats['max_s'])}]"
        if "min_s" in stats
        else _fmt(stats["median_s"])
    )


def _fmt_x(stats: Mapping[str, Any]) -> str:
    return f"{stats['median_x']:.3g}x [{stats['min_x']:.3g} .. {stats['max_x']:.3g}]"


def _fmt_value(t: Mapping[str, Any], value: float) -> str:
    return _fmt(value) if "[s]" in t["name"] else f"{value:.3g}"


def _fmt_targets(targets: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = []
    for t in targets:
        verdict = "MET" if t["met"] else "NOT MET"
        threshold = _fmt(t["threshold"]) if "[s]" in t["name"] else f"{t['threshold']:g}"
        limit = f"; limit {_fmt_value(t, t['limit'])}" if t.get("limit") is not None else ""
        note = f" ({t['note']})" if t.get("note") else ""
        lines.append(
            f"  target {t['name']} {t['op']} {threshold}: {_fmt_value(t, t['value'])} -> "
            f"{verdict}{limit}{note}"
        )
    return lines


def _summary(results: Mapping[str, Any]) -> list[str]:
    """Every target of every robot, one line each, with the verdict."""
    lines = []
    for r in results["robots"]:
        for section in _SECTION_FORMATTERS:
            for line in _fmt_targets(r.get(section, {}).get("targets", [])):
                lines.append(f"  {r['robot']}: {line.strip()}")
    if not lines:
        return []
    met = sum("-> MET" in line for line in lines)
    return ["", f"Targets: {met} of {len(lines)} met", *lines]


def format_report(results: Mapping[str, Any]) -> str:
    """A readable text report of :func:`run_benchmarks` output."""
    m, s = results["machine"], results["settings"]
    lines = [
        f"parallel_lqr benchmarks ({'quick' if s['quick'] else 'full'} run, "
        f"{s['repeats']} rounds per figure; median [min .. max] over rounds)",
        f"machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, pin {m['pinocchio']}, BLAS {m['blas']}; "
        f"BLAS threads {m.get('blas_threads', 'unchanged')}; "
        f"OPENBLAS_CORETYPE {m['openblas_coretype'] or 'unset'}; load average {m['load_average']}",
        _format_native(m.get("native_core")),
    ]
    for r in results["robots"]:
        lines.append("")
        lines.append(f"== {r['robot']} (nq {r['nq']}, nu {r['nu']}, d_X {r['d_X']}) ==")
        if "error" in r:
            lines.append(f"  error: {r['error']}")
        if "swing_error" in r:
            lines.append(f"  swing reference failed ({r['swing_error']}); the hold one is used")
        for section, title in (
            ("control_law", "1. Control law, per call"),
            ("linearisation", "2. Linearisation, per call"),
            ("synthesis", "3. Gain synthesis (TrajectoryLQR)"),
            ("simulation", "4. Closed-loop simulation"),
            ("kinematics", "5. Kinematics, per call"),
            ("c_export", "7. Control law exported to C, per call"),
            ("mujoco", "8. MuJoCo plant against the package's, one 1 ms step"),
        ):
            if section not in r:
                continue
            sec = r[section]
            lines.append(title)
            if "error" in sec:
                lines.append(f"  error: {sec['error']}")
                continue
            lines += _SECTION_FORMATTERS[section](sec)
            lines += _fmt_targets(sec.get("targets", []))
    if "scaling" in results:
        lines.append("")
        lines += _format_scaling(results["scaling"])
    lines += _summary(results)
    lines.append("")
    lines.append(f"elapsed {results['elapsed_s']:.1f} s")
    return "\n".join(lines)


def _format_law(sec: Mapping[str, Any]) -> list[str]:
    t = sec["timings"]
    return [
        f"  reference: {sec['reference']}, {sec['reference_duration_s']:g} s, {sec['knots']} "
        f"knots; {sec['samples']} random (x, t)",
        f"  trajectory LQR   {_fmt_t(t['trajectory_lqr'])}",
        f"  fixed-point LQR  {_fmt_t(t['fixed_point_lqr'])}",
        f"  computed torque  {_fmt_t(t['computed_torque'])}",
        f"  CT / LQR         {_fmt_x(sec['ratios']['computed_torque/trajectory_lqr'])}",
    ]


def _format_lin(sec: Mapping[str, Any]) -> list[str]:
    t, d = sec["timings"], sec["max_relative_difference"]
    return [
        f"  exact            {_fmt_t(t['exact'])}",
        f"  central FD       {_fmt_t(t['finite_differences'])} "
        f"({sec['g_evaluations_per_fd']} evaluations of g)",
        f"  g alone          {_fmt_t(t['g'])}",
        *(
            [
                f"  Pinocchio's computeConstraintDynamicsDerivatives (wrong ddq/dq for loops "
                f"between moving bodies, a cost floor) "
                f"{_fmt_t(t['pin_constraint_dynamics_derivatives'])}"
            ]
            if "pin_constraint_dynamics_derivatives" in t
            else []
        ),
        f"  FD / exact       {_fmt_x(sec['ratios']['finite_differences/exact'])}",
        f"  agreement over {sec['states']} states: max relative difference g_x {d['g_x']:.2g}, "
        f"g_u {d['g_u']:.2g}, g_x U {d['g_x_tangent']:.2g}",
    ]


def _format_synthesis(sec: Mapping[str, Any]) -> list[str]:
    lines = []
    for name, e in sec["references"].items():
        p = e["parts"]
        shares = ", ".join(
            f"{part} {p[part]['share'] * 100:.0f}% ({_fmt(p[part]['median_s'])}, "
            f"{_fmt(p[part]['per_knot_s'])}/knot)"
            for part in ("basis", "linearisation", "riccati", "other")
        )
        lines.append(
            f"  {name}: {e['duration_s']:g} s, {e['knots']} knots: total {_fmt_t(e['total'])}"
        )
        lines.append(f"    {shares}")
    return lines


def _format_native(status: Mapping[str, Any] | None) -> str:
    if not status:
        return "native core: not recorded"
    if status.get("used"):
        return f"native core: used ({status['compiler']} {status['flags']})"
    return f"native core: not used ({status.get('reason', 'off')})"


def _format_simulation(sec: Mapping[str, Any]) -> list[str]:
    b = sec["step_breakdown"]
    lines = [
        f"  {sec['duration_s']:g} s at {sec['pose']}, {sec['rate_hz']:g} Hz, {sec['integrator']}",
        f"  wall time {_fmt_t(sec['wall_time'])}; real-time factor "
        f"{_fmt_x(sec['real_time_factor'])}; {_fmt(sec['per_step_s'])} per step; "
        f"max drift {sec['max_drift']:.2g}; {sec['projections']} projections",
        "  one step, parts timed alone: "
        + ", ".join(f"{name} {_fmt(v['median_s'])}" for name, v in b.items())
        + f"; rest of the loop {_fmt(sec['unaccounted_per_step_s'])}",
    ]
    if "per_step_breakdown_s" in sec:
        used = sec.get("native_core", {}).get("used")
        lines.append(
            f"  one step ({'native core' if used else 'Python path'}): "
            + ", ".join(f"{name} {_fmt(v)}" for name, v in sec["per_step_breakdown_s"].items())
        )
    floor = sec["floor"]
    if "pin_constraint_dynamics" in floor:
        lines.append(
            f"  floor: pin.constraintDynamics {_fmt(floor['pin_constraint_dynamics']['median_s'])}"
            f" per call, g {_fmt(floor['g']['median_s'])}, g / constraintDynamics "
            f"{_fmt_x(floor['g/pin_constraint_dynamics'])} (|a - g| "
            f"{floor['max_abs_difference_to_g']:.2g})"
        )
    lines.append(
        f"  real-time factor with 4 calls of g from Python per step and nothing else: "
        f"{sec['rtf_bound_g_only']:.3g}x; estimate with g = pin.constraintDynamics: "
        + (
            "-"
            if sec["rtf_estimate_pinocchio_g"] is None
            else f"{sec['rtf_estimate_pinocchio_g']:.3g}x"
        )
        + (
            ""
            if sec.get("rtf_limit") is None
            else f"; limit with {_LIMIT_STEP[bool(sec.get('native_core', {}).get('used'))]} "
            f"+ the law per step: {sec['rtf_limit']:.3g}x"
        )
    )
    return lines


_LIMIT_STEP = {True: "the native plant step", False: "4 constraintDynamics"}
"""What the real-time factor's limit counts per step, by where the step ran."""


def _format_kinematics(sec: Mapping[str, Any]) -> list[str]:
    lines = [f"  {sec['samples']} samples, perturbation {sec['perturbation_rad']:g} rad"]
    for group, title in (("projection", "projection"), ("forward_kinematics", "forward kin.")):
        lines.append(f"  {title}:")
        for name, e in sec[group].items():
            if "error" in e:
                lines.append(f"    {name:28s} error: {e['error']}")
                continue
            dist = next((v for k, v in e.items() if k.startswith("max_distance_to_")), None)
            extra = ""
            if "model_reduction" in e:
                extra = f"; of which model reduction {_fmt(e['model_reduction']['median_s'])}"
            lines.append(
                f"    {name:28s} {_fmt_t(e['time'])}, {e['iterations_mean']:.2f} it, "
                f"residual <= {e['max_residual']:.1g}, max |dq| "
                f"{'-' if dist is None else f'{dist:.1g}'}{extra}"
            )
    return lines


def _format_c_export(sec: Mapping[str, Any]) -> list[str]:
    lines = [f"  trajectory law on the {sec['reference']} reference, {sec['knots']} knots"]
    for law, title in (("fixed_point", "fixed point"), ("trajectory", "trajectory ")):
        t = sec["timings"][law]
        lines.append(
            f"  {title}  C {_fmt_t(t['c'])} (best pass; mean {_fmt_t(t['c_mean'])}); "
            f"from Python: cffi call {_fmt_t(t['cffi_call'])}, "
            f"CompiledLaw {_fmt_t(t['compiled_law_call'])}"
        )
    for est, title in (
        ("estimator_fixed_point", "fixed point"),
        ("estimator_trajectory", "trajectory "),
    ):
        if est in sec["timings"]:
            t = sec["timings"][est]
            lines.append(
                f"  estimator, {title}: plqr_estimator_update C {_fmt_t(t['c'])} "
                f"(best pass; mean {_fmt_t(t['c_mean'])})"
            )
    return lines


def _format_mujoco(sec: Mapping[str, Any]) -> list[str]:
    m = sec["mujoco"]
    return [
        f"  at {sec['pose']}; MuJoCo {m['mujoco_version']}, {m['integrator']}, "
        f"timestep {m['timestep']:g} s, solimp d {m['solimp'][0]:g}",
        f"  package's plant (RK4 + drift check + projection) {_fmt_t(sec['package_step'])}; "
        f"MuJoCo plant {_fmt_t(sec['mujoco_step'])} "
        f"(with a push {_fmt_t(sec['mujoco_step_with_push'])})",
        f"  package / MuJoCo per step {_fmt_x(sec['package_step/mujoco_step'])}; "
        f"g {_fmt_t(sec['g'])} vs mj_forward {_fmt_t(sec['mj_forward'])} "
        f"({_fmt_x(sec['g/mj_forward'])}); one-step |dq| {sec['one_step_max_q_difference']:.2g}",
    ]


_SECTION_FORMATTERS: dict[str, Callable[[Mapping[str, Any]], list[str]]] = {
    "control_law": _format_law,
    "linearisation": _format_lin,
    "synthesis": _format_synthesis,
    "simulation": _format_simulation,
    "kinematics": _format_kinematics,
    "c_export": _format_c_export,
    "mujoco": _format_mujoco,
}


def _format_scaling(sec: Mapping[str, Any]) -> list[str]:
    keys = (
        "derivatives",
        "basis_per_knot",
        "riccati_per_knot",
        "care",
        "trajectory_lqr_law",
        "fixed_point_lqr_law",
        "computed_torque_law",
    )
    heads = ("deriv", "basis/knot", "Riccati/knot", "CARE", "traj law", "fixed law", "CT law")
    lines = [f"6. Scaling: {sec['family']}"]
    lines.append(f"  {'k':>3} {'nq':>4} {'d_X':>4} " + " ".join(f"{h:>12}" for h in heads))
    for r in sec["rows"]:
        cells = [_fmt((r["timings"].get(key) or {}).get("median_s")) for key in keys]
        flag = "" if r["mobility_ok"] else "  (mobility != nu!)"
        lines.append(
            f"  {r['k']:>3} {r['nq']:>4} {r['d_X']:>4} "
            + " ".join(f"{c:>12}" for c in cells)
            + flag
        )
    fits = sec["fits"]

    def exp(key: str, which: str) -> str:
        v = fits[key][which]
        return "-" if v is None else f"{v:.2f}"

    lines.append(
        "  growth exponent (all sizes)  " + " ".join(f"{exp(k, 'exponent_all'):>12}" for k in keys)
    )
    lines.append(
        "  growth exponent (last 4)     " + " ".join(f"{exp(k, 'exponent_tail'):>12}" for k in keys)
    )
    skipped = [r for r in sec["rows"] if r.get("riccati_skipped")]
    if skipped:
        lines.append(
            "  Riccati skipped for k = "
            + ", ".join(str(r["k"]) for r in skipped)
            + f": {skipped[0]['riccati_skipped']}"
        )
    return lines


def plot_scaling(results: Mapping[str, Any], path: str | Path) -> Path:
    """Draw the scaling study (log-log time against nq = d_X) into an image file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sec = results["scaling"]
    rows = sec["rows"]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for key, label in SCALING_SERIES.items():
        if key == "linearisation_per_knot":
            continue
        pts = [(r["nq"], r["timings"][key]["median_s"]) for r in rows if r["timings"].get(key)]
        if not pts:
            continue
        slope = sec["fits"][key]["exponent_tail"] or sec["fits"][key]["exponent_all"]
        suffix = "" if slope is None else f" (slope {slope:.1f})"
        ax.loglog(*zip(*pts, strict=True), "o-", label=label + suffix)
    ax.set_xticks([r["nq"] for r in rows], [str(r["nq"]) for r in rows])
    ax.minorticks_off()
    ax.set_xlabel("nq = d_X (stack of k five-bar loops)")
    ax.set_ylabel("time [s]")
    ax.set_title("parallel_lqr: cost against mechanism size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
