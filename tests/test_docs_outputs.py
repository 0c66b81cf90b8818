"""Every command output shown in the docs is what the command prints now (issue 13).

After a change of output, ``python docs/hooks/outputs.py --write`` rewrites the blocks.
"""

from __future__ import annotations

import importlib.util
import sys

import pytest

from .conftest import ROOT

_spec = importlib.util.spec_from_file_location("docs_outputs", ROOT / "docs/hooks/outputs.py")
outputs = importlib.util.module_from_spec(_spec)
sys.modules["docs_outputs"] = outputs  # dataclasses look their module up there
_spec.loader.exec_module(outputs)

SHOWN = outputs.shown_outputs()


def test_the_docs_show_command_outputs():
    assert len(SHOWN) >= 4
    assert {s.page.name for s in SHOWN} >= {"getting-started.md", "guide-new-robot.md"}


@pytest.mark.parametrize("shown", SHOWN, ids=[s.where for s in SHOWN])
def test_shown_output_is_what_the_command_prints(shown, tmp_path):
    actual = outputs.run(shown)
    assert outputs.compare(shown, actual), (
        f"{shown.where}: the output shown for '{shown.command}' is stale; "
        "run 'python docs/hooks/outputs.py --write'.\nNow it prints:\n" + "\n".join(actual)
    )


def test_numbers_at_rounding_level_compare_equal_and_nothing_else_does(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```console\n$ x\nresidual 3.92e-13, measure 8.2e-17, 0.0375\n```\n")
    (shown,) = outputs.shown_outputs([page])
    assert outputs.compare(shown, ["residual 1.1e-12, measure -2.6e-18, 0.0375"])
    assert not outputs.compare(shown, ["residual 3.92e-13, measure 8.2e-17, 0.0376"])
    assert not outputs.compare(shown, ["residual 3.92e-8, measure 8.2e-17, 0.0375"])
    assert outputs.compare(shown, ["residual 0, measure 8.2e-17, 0.0375"])  # 0 elsewhere
    assert not outputs.compare(shown, ["residual 3.92e-13, measure 8.2e-17, 1.0375"])


def test_a_truncated_block_compares_its_first_lines_only(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```console\n$ parallel-lqr --help\nusage: x\n...\n```\n")
    (shown,) = outputs.shown_outputs([page])
    assert shown.truncated and shown.expected == ["usage: x"]
    assert outputs.compare(shown, ["usage: x", "more"])
    assert not outputs.compare(shown, ["usage: y", "more"])
    outputs.write(shown, ["usage: y", "more"])
    assert page.read_text() == "```console\n$ parallel-lqr --help\nusage: y\n...\n```\n"


def test_commands_without_output_are_examples_and_not_run(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "<!-- setup: python s.py -->\n```console\n$ parallel-lqr a\n$ parallel-lqr b\nout\n```\n"
    )
    (shown,) = outputs.shown_outputs([page])
    assert shown.command == "parallel-lqr b" and shown.setup == "python s.py"


def test_a_page_run_in_order_runs_its_commands_in_one_folder_one_after_the_other(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "<!-- outputs: in order, in one folder -->\n"
        "<!-- setup: python -c \"open('a.txt', 'w').write('1')\" -->\n```console\n"
        "$ python -c \"print(open('a.txt').read()); open('a.txt', 'a').write('2')\"\n1\n```\n"
        "text\n```console\n$ python -c \"print(open('a.txt').read())\"\n12\n```\n"
    )
    first, second = outputs.shown_outputs([page])
    assert len(second.steps) == 3 and second.steps[:2] == first.steps
    assert outputs.compare(first, outputs.run(first))
    folder = outputs._SESSIONS[page][0]
    assert outputs.compare(second, outputs.run(second))  # after the first, in its folder
    assert outputs._SESSIONS[page][0] == folder
    del outputs._SESSIONS[page]
    assert outputs.compare(second, outputs.run(second))  # alone: the steps above replayed
