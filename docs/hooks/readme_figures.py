"""The README's figures, written from the records the campaigns and the benchmarks saved.

The block between ``<!-- figures:begin -->`` and ``<!-- figures:end -->`` in
``README.md`` is made from ``docs/results.json`` (case A campaigns,
``benchmarks/robustness.py``), ``docs/results_mujoco.json`` (the MuJoCo
campaign, ``benchmarks/mujoco_campaigns.py``) and, when present,
``docs/benchmarks.json`` (``parallel-lqr bench --json``), each with the
machine it was measured on.  ``tests/test_readme.py`` checks that the README
holds exactly this text; after a new run of a campaign or of the benchmarks,

    python docs/hooks/readme_figures.py --write

rewrites the block.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"


def _load(name: str) -> dict | None:
    path = ROOT / "docs" / name
    return json.loads(path.read_text()) if path.is_file() else None


def _machine(m: dict | str) -> str:
    if isinstance(m, str):
        return m
    parts = [
        m.get("cpu") or m.get("machine") or m.get("arch"),
        f"{m.get('cores')} cores" if m.get("cores") else None,
        f"Python {m['python']}" if m.get("python") else None,
    ]
    if m.get("load_average"):
        parts.append(f"load average {m['load_average'][0]:.2g} at the start")
    return ", ".join(p for p in parts if p)


def figures() -> str:
    """The README block, from the saved records."""
    lines = []
    a = _load("results.json")
    if a:
        paper, ct = a["paper"], a["ct"]
        lines.append(
            f"- **Case A**, holding the 1 kg load at the five-bar's singular `upright` pose "
            f"under the paper's pushes (ten 0.2 s pushes of up to 15 N over 30 s): the "
            f"tangent-space LQR recovers in {round(paper['recovery_rate'] * paper['trials'])} "
            f"of {paper['trials']} seeds, peak joint error {paper['max_error']['max']:.2f} rad "
            f"(median {paper['max_error']['median']:.2f}), peak torque {paper['max_action']:.0f} "
            f"N m; computed torque recovers in {round(ct['recovery_rate'] * ct['trials'])} of "
            f"{ct['trials']}, saturated at {ct['max_action']:.0f} N m. The largest push range "
            f"that every seed recovers from is {a['largest_force']:.1f} N. "
            f"(`benchmarks/robustness.py`, `docs/results.json`; {_machine(a['machine'])}.)"
        )
        variants = a.get("variants", {})
        if variants:
            parts = [
                f"{name}: {round(v['recovery_rate'] * v['trials'])}/{v['trials']}"
                for name, v in variants.items()
            ]
            lines.append(
                "- **Case A under model error, noise and actuator limits** (strict recovery, "
                "seeds recovered): " + "; ".join(parts) + "."
            )
    m = _load("results_mujoco.json")
    if m:
        c = m["case_a"]
        lines.append(
            f"- **Case A on MuJoCo** (`--plant mujoco`): the LQR designed on Pinocchio's model "
            f"recovers in {c['mujoco']['recovered']} of {c['seeds']} seeds, peak error "
            f"{c['mujoco']['peak_error']['max']:.3f} rad; per seed it differs from the package's "
            f"own plant by {c['peak_relative_difference']['max']:.1e} (relative, largest over "
            f"{c['compared_seeds']} seeds). (`docs/results_mujoco.json`; "
            f"{_machine(m['machine'])}.)"
        )
    b = _load("benchmarks.json")
    if b:
        targets = [
            t
            for r in b.get("robots", [])
            for s in r.values()
            if isinstance(s, dict)
            for t in s.get("targets", [])
        ]
        parts = [
            f"{t['name']} {t['value']:.3g} ({t['op']} {t['threshold']:g}: "
            f"{'met' if t['met'] else 'NOT MET'})"
            for t in targets
        ]
        lines.append(
            "- **Cost** (`parallel-lqr bench --json`, `docs/benchmarks.json`; "
            f"{_machine(b['machine'])}): " + "; ".join(parts) + "."
        )
    return "\n".join(lines)


def block(text: str) -> str:
    """The README's current block (between the markers)."""
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[start:end].strip("\n")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite the README's block")
    args = parser.parse_args()
    text = README.read_text()
    new = figures()
    if block(text) == new:
        return 0
    if not args.write:
        print("README.md: the figures block is not what the records say")
        return 1
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    README.write_text(text[:start] + "\n" + new + "\n" + text[end:])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
