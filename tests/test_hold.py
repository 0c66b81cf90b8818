"""Test case A as a typed record, with the files it writes, and its recovery criteria."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from parallel_lqr.hold import HoldOptions, HoldReport, hold_run, score_hold
from parallel_lqr.preload import holding_equilibrium


def test_hold_run_returns_a_typed_report_whose_dict_is_the_commands_json(five_bar, tmp_path):
    report = hold_run(five_bar, HoldOptions(duration=3.0), tmp_path, stem="a")
    assert isinstance(report, HoldReport) and report.controller == "lqr"
    assert report.pose == "upright" and report.recovered
    np.testing.assert_array_equal(report.equilibrium.u, holding_equilibrium(five_bar, "upright").u)
    data = report.to_dict()
    assert list(data)[:3] == ["recovered", "max_error", "final_error"]
    assert data["u0"] == report.equilibrium.u.tolist() and data["pose"] == "upright"
    assert [p.name for p in report.files] == ["a.png", "a.svg", "a.npz", "a.csv"]
    assert all(p.stat().st_size > 0 for p in report.files)
    json.dumps(data)


def test_hold_run_without_a_folder_writes_nothing(five_bar, tmp_path):
    report = hold_run(five_bar, HoldOptions(duration=0.5, controller="ct", pose="home"))
    assert report.files == () and "files" not in report.to_dict()
    assert report.result.times[-1] == pytest.approx(0.5)


def test_score_hold_counts_recovery_before_each_next_push(five_bar):
    report = hold_run(five_bar, HoldOptions(duration=3.0))
    score = score_hold(five_bar, report.result, report.rest, report.result.disturbances)
    assert score["recovered"] == report.recovered and score["max_error"] == report.max_error


def test_a_run_that_is_not_recovered_says_why(five_bar):
    noisy = hold_run(five_bar, HoldOptions(duration=3.0, noise=0.01))
    assert not noisy.recovered and noisy.diverged_at is None
    assert re.fullmatch(
        r"final error [0-9.e-]+ rad > 0\.001 rad, 1\.3 s after the last push; the slowest "
        r"closed-loop mode decays at 2\.75 1/s \(the LQR weights k_v and k_u set it\)",
        noisy.shortfall,
    )
    assert noisy.to_dict()["shortfall"] == noisy.shortfall
    lost = hold_run(five_bar, HoldOptions(duration=4.0, max_force=200.0))
    assert lost.shortfall == f"diverged at {lost.diverged_at:.3f} s"
    assert hold_run(five_bar, HoldOptions(duration=3.0)).shortfall is None


def test_errors_by_unit_cover_the_joints_the_recovery_counts(rssr_skew):
    # with idle motions, max_error and final_error leave their joints out (the rod
    # swings on as a hanging pendulum); the per-unit figures the command prints must too
    report = hold_run(rssr_skew, HoldOptions(duration=3.0, effort_limit=False)).to_dict()
    assert report["max_error_by_unit"] == {"rad": pytest.approx(report["max_error"])}
    assert report["final_error_by_unit"] == {"rad": pytest.approx(report["final_error"])}
