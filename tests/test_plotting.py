"""Figures (parallel_lqr.plotting): the case B figure of the paper's Fig. 7, with errors
and torques."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from parallel_lqr import load_robot  # noqa: E402
from parallel_lqr.plotting import joint_colors, plot_case_b  # noqa: E402
from parallel_lqr.track import TrackOptions, track_run, write_track_figure  # noqa: E402
from parallel_lqr.trajectory import Trajectory  # noqa: E402


def _case_b_runs():
    robot = load_robot("four_bar")
    reference = Trajectory.load(
        robot.description.path.parent / "plan.npz", nx=robot.nx, nu=robot.nu
    )
    options = TrackOptions(max_force=2.0, seed=1)
    reports = [
        track_run(robot, reference, options),
        track_run(robot, reference, TrackOptions(max_force=2.0, seed=1, controller="ct")),
    ]
    return robot, reference, reports


def test_case_b_figure_has_angle_error_and_log_torque_axes_with_a_full_legend(tmp_path):
    robot, reference, reports = _case_b_runs()
    results = {r.controller.upper(): r.result for r in reports}
    errors = {
        r.controller.upper(): np.abs(
            r.result.states[:, : robot.nq]
            - np.array([reference.at(t)[0][: robot.nq] for t in r.result.times])
        ).max(axis=1)
        for r in reports
    }
    fig = plot_case_b(
        results, reference.times, reference.states, errors, [0.5], robot.effort_limits()
    )
    axes = fig.axes
    assert len(axes) == 4  # LQR angles, CT angles, errors, torques
    assert axes[2].get_yscale() == "log" and axes[3].get_yscale() == "log"
    assert "tracking error" in axes[2].get_ylabel()
    assert "max |u|" in axes[3].get_ylabel()
    labels = {t.get_text() for t in axes[3].get_legend().get_texts()}
    assert {"LQR", "CT", "effort limit", "singularity crossing", "push"} <= labels
    angle_labels = {t.get_text() for t in axes[0].get_legend().get_texts()}
    assert {"crank", "coupler", "rocker", "reference"} <= angle_labels
    # the same joint has the same colour in both controllers' panels
    assert axes[0].lines[0].get_color() == axes[1].lines[0].get_color()


def test_a_diverged_run_is_named_in_the_legend():
    robot, reference, reports = _case_b_runs()
    res = reports[0].result
    diverged = type(res)(**{**res.__dict__, "diverged_at": 0.5})
    fig = plot_case_b(
        {"LQR": res, "CT": diverged},
        reference.times,
        reference.states,
        {"LQR": np.ones(res.times.size), "CT": np.ones(res.times.size)},
    )
    labels = {t.get_text() for t in fig.axes[2].get_legend().get_texts()}
    assert "diverged" in labels


def test_joint_colours_are_one_per_joint():
    assert len(set(joint_colors(5))) == 5


def test_write_track_figure_writes_png_and_svg(tmp_path):
    robot, _, reports = _case_b_runs()
    paths = write_track_figure(reports, tmp_path, robot=robot)
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert all(p.stat().st_size > 0 for p in paths)


def test_case_a_figure_keeps_joint_colours_draws_the_limit_and_ct_request(tmp_path):
    from parallel_lqr.hold import HoldOptions, hold_run
    from parallel_lqr.plotting import plot_errors

    robot = load_robot("five_bar")
    report = hold_run(robot, HoldOptions(duration=3.0, controller="ct"))  # one push, at 1.5 s
    eq_x = report.result.states[0]
    fig = plot_errors(report.result, eq_x, effort_limit=robot.effort_limits())
    errors, actions = fig.axes
    colour = {line.get_label(): line.get_color() for line in errors.lines}
    labels = [t.get_text() for t in actions.get_legend().get_texts()]
    assert "effort limit q1" in labels
    assert any(label.startswith("u q1 requested (peak") for label in labels)
    applied = {line.get_label(): line.get_color() for line in actions.lines}
    assert applied["u q1"] == colour["q1"] and applied["u q5"] == colour["q5"]
