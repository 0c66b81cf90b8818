"""How the commands print numbers: values by unit, vectors, poles, crossings,
limit events, effort and estimation summaries, with sensible precision."""

from __future__ import annotations

from typing import Any

import numpy as np

from parallel_lqr.joints import format_quantity


def format_by_unit(values: dict[str, float], digits: int) -> str:
    return ", ".join(f"{v:.{digits}g} {unit}" for unit, v in values.items())


def limit_lines(name: str, events: list[dict[str, Any]], units: dict[str, Any]) -> None:
    for e in events:
        unit = units["joints"][e["joint"]]["position"]
        print(
            f"{name}: joint {e['joint']} left its limits [{e['lower']:g}, {e['upper']:g}] {unit} "
            f"at t = {e['time']:.4g} s ({e['value']:.4g} {unit})"
        )


def print_estimation(rep: dict[str, Any]) -> None:
    if rep.get("estimator"):
        print(
            f"  {rep['estimator']} estimator on {', '.join(rep['sensors'])}: max estimation "
            f"error {rep['max_estimation_error']:.3g} rad, "
            f"final {rep['final_estimation_error']:.2g} rad"
        )


def print_effort(effort: dict[str, Any], units: list[str]) -> None:
    limits = [np.nan if v is None else v for v in effort["limits"].values()]
    line = f"effort limits    {format_quantity(limits, units)}"
    if effort["margin"] is not None:
        margin = [np.nan if v is None else v for v in effort["margin"].values()]
        line += f", margin {format_quantity(margin, units)} at the holding action"
    print(line)
    for warning in effort["warnings"]:
        print(f"warning          {warning}")


def format_vector(values: Any) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + "]"


def format_position(values: Any) -> str:
    return "(" + ", ".join(f"{v + 0.0:.3f}" for v in np.round(values, 3)) + ") m"


def format_poles(pairs: Any) -> str:
    """``-6.6, 0+15.5j``: parts below 1e-9 of the pole's size are rounding, shown as 0."""

    def part(value: float, size: float) -> float:
        return 0.0 if abs(value) <= 1e-9 * size else value

    out = []
    for re_, im_ in pairs:
        size = float(np.hypot(re_, im_))
        re_, im_ = part(re_, size), part(im_, size)
        out.append(f"{re_:.3g}{im_:+.3g}j" if im_ else f"{re_:.3g}")
    return ", ".join(out)


def format_crossings(times: list[float]) -> str:
    """``singularity crossings at 0.412, 0.871 s``, or ``no singularity crossing``."""
    if not times:
        return "no singularity crossing"
    return f"singularity crossings at {', '.join(f'{t:.3f}' for t in times)} s"
