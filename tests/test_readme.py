"""The README's figures are the ones the campaigns and the benchmarks saved (issue 13)."""

from __future__ import annotations

import importlib.util
import sys

from .conftest import ROOT

_spec = importlib.util.spec_from_file_location(
    "readme_figures", ROOT / "docs/hooks/readme_figures.py"
)
readme_figures = importlib.util.module_from_spec(_spec)
sys.modules["readme_figures"] = readme_figures
_spec.loader.exec_module(readme_figures)


def test_readme_figures_are_the_saved_records():
    text = (ROOT / "README.md").read_text()
    assert readme_figures.block(text) == readme_figures.figures(), (
        "README.md's figures differ from docs/results*.json / docs/benchmarks.json; "
        "run 'python docs/hooks/readme_figures.py --write'"
    )


def test_readme_figures_name_their_machine():
    text = readme_figures.figures()
    assert text.count("cores") >= 1 and "Case A" in text
