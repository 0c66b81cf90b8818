"""Every script in examples/ runs to completion in its quick setting.

The scripts are found with a glob, so a new example is covered as soon as it is added.
Each one runs in its own interpreter, as a user would run it, with ``--quick`` and its
outputs sent to a temporary folder; it must exit with status 0 (the examples check their
own claims and exit with 1 when, say, the robot does not recover).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
TIMEOUT = 120.0  # [s] a hung example fails instead of blocking the suite; not a speed test


def test_there_are_examples_to_run():
    assert EXAMPLES, f"no scripts found in {ROOT / 'examples'}"


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_to_completion_in_quick_mode(script: Path, tmp_path: Path):
    env = {**os.environ, "PARALLEL_LQR_QUICK": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(script), "--quick", "--out", str(tmp_path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert proc.returncode == 0, (
        f"{script.name} exited with {proc.returncode}\n"
        f"--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}"
    )


def test_every_example_has_a_main_guard_and_a_quick_option():
    for script in EXAMPLES:
        text = script.read_text(encoding="utf-8")
        assert 'if __name__ == "__main__":' in text, f"{script.name} has no __main__ guard"
        assert "--quick" in text, f"{script.name} takes no --quick option"
