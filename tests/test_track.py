"""Test case B as a typed record, with the files it writes; the controllers both cases take."""

from __future__ import annotations

import json

import pytest

from parallel_lqr import ControllerError, Trajectory
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.track import TrackOptions, TrackReport, track_comparison, track_run

from .conftest import FIVE_BAR


@pytest.fixture(scope="module")
def short_throw():
    """The first 0.4 s of the stored throw (through no singularity: quick to track)."""
    throw = Trajectory.load(FIVE_BAR.parent / "throw.npz")
    keep = throw.times <= 0.4
    return Trajectory(throw.times[keep], throw.states[keep], throw.actions[keep])


def test_track_run_and_the_comparison_write_records_figure_and_json(
    five_bar, short_throw, tmp_path
):
    report = track_run(five_bar, short_throw, TrackOptions(), tmp_path, stem="b")
    assert isinstance(report, TrackReport) and report.tracked and report.controller == "lqr"
    assert [p.name for p in report.files] == ["b.npz", "b.csv"]
    summary = track_comparison(five_bar, short_throw, ["lqr", "ct"], TrackOptions(), tmp_path / "c")
    assert set(summary) == {"lqr", "ct", "figures"}
    assert summary["lqr"]["max_error"] == pytest.approx(report.max_error)
    assert json.loads((tmp_path / "c" / "track.json").read_text())["ct"]["controller"] == "ct"
    assert {p.split("/")[-1] for p in summary["figures"]} == {"track.png", "track.svg"}


def test_an_unknown_controller_is_refused_with_the_choices(five_bar, short_throw):
    with pytest.raises(ControllerError, match="controller must be one of lqr, ct, got 'pid'"):
        hold_run(five_bar, HoldOptions(controller="pid"))
    with pytest.raises(ControllerError, match="got 'pid'"):
        track_run(five_bar, short_throw, TrackOptions(controller="pid"))
