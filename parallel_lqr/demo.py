"""``parallel-lqr demo``: the paper's two test cases on the five-bar, end to end.

Case A (Section VI-A): hold the load at the singular ``upright`` pose under ten
random pushes, LQR and computed torque.  Case B (Section VI-B): track the
stored singularity-crossing throw under pushes, LQR and computed torque.
Writes figures (PNG + SVG), standalone HTML animations, the run records and
``summary.json`` into one folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from parallel_lqr.files import check_out_dir, json_text, write_file
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.robot import load_robot
from parallel_lqr.track import TrackOptions, track_comparison
from parallel_lqr.trajectory import Trajectory


def run_demo(out: Path, *, progress: bool = True) -> dict[str, Any]:
    """Run both test cases and write everything into ``out``; returns the summary."""
    from tqdm import tqdm

    out = check_out_dir(out)
    robot = load_robot("five_bar")  # the shipped robot, from the source tree or the wheel
    throw = robot.description.path.parent / "throw.npz"
    steps = ["case A: LQR", "case A: computed torque", "case B: LQR and computed torque"]
    summary: dict[str, Any] = {"robot": robot.name, "output": str(out.resolve())}
    bar = tqdm(total=len(steps), disable=not progress, unit="step", desc="demo")

    for name, label in (("lqr", steps[0]), ("ct", steps[1])):
        bar.set_postfix_str(label)
        stem = f"case_a_{name}"
        report = hold_run(
            robot, HoldOptions(controller=name), out, stem=stem, html=out / f"{stem}.html"
        )
        summary[stem] = report.to_dict()
        bar.update(1)

    bar.set_postfix_str(steps[2])
    if throw.is_file():
        reference = Trajectory.load(throw)
        summary["case_b"] = track_comparison(
            robot,
            reference,
            ["lqr", "ct"],
            TrackOptions(),
            out / "case_b",
            html={"lqr": out / "case_b.html", "ct": out / "case_b_ct.html"},
        )
    else:
        summary["case_b"] = {"missing": f"{throw} not found: case B needs the stored throw"}
    bar.update(1)
    bar.close()
    write_file(out / "summary.json", json_text(summary, indent=2), "summary")
    if progress:
        print(table(summary))
    return summary


def table(summary: dict[str, Any]) -> str:
    """The short results table the demo prints."""
    rows = [("case", "controller", "result", "max error [rad]", "max torque [N m]")]
    for name in ("lqr", "ct"):
        rep = summary.get(f"case_a_{name}")
        if rep:
            result = "recovered" if rep["recovered"] else "lost"
            rows.append(("A", name.upper(), result, f"{rep['max_error']:.3g}", _torque(rep)))
    case_b = summary.get("case_b", {})
    if "missing" in case_b:
        rows.append(("B", "-", "not run: " + case_b["missing"], "", ""))
    for name in ("lqr", "ct"):
        rep = case_b.get(name)
        if rep:
            result = "tracked" if rep["tracked"] else "lost"
            if rep["diverged_at"] is not None:
                result += f" (diverged at {rep['diverged_at']:.3f} s)"
            error = f"{rep['max_error']:.3g}"
            if rep["diverged_at"] is not None:
                error += " until it diverged"
            rows.append(("B", name.upper(), result, error, _torque(rep)))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines) + f"\nwrote {summary['output']}"


def _torque(rep: dict[str, Any]) -> str:
    text = f"{rep['max_action']:.4g}"
    if rep.get("saturated"):
        text += f" (saturated; asked {rep['max_commanded_action']:.3g})"
    return text
