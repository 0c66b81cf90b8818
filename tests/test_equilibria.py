"""Honest statics (issue 15): no command claims to hold a pose no action can hold.

Equilibria are checked against EQUILIBRIUM_TOL, stabilizability hints are tested
on the holding family, effort limits are checked before a run, units follow the
joint type, and URDF position limits are reported by simulations.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import parallel_lqr as pl
from parallel_lqr.cli import main
from parallel_lqr.dynamics import EQUILIBRIUM_TOL, dynamics_of
from parallel_lqr.errors import (
    ControllerError,
    EffortLimitError,
    EquilibriumError,
    NotStabilizableError,
)
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.report import check_report

from .conftest import FIVE_BAR, make_five_bar_variant

TWO_RPR = pl.robot_path("two_rpr")
THROW = FIVE_BAR.parent / "throw.npz"


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *args], capture_output=True, text=True
    )


# ------------------------------------------------------------- equilibria
def test_the_best_action_at_a_singularity_with_gravity_along_its_motion_leaves_a_residual(
    five_bar_sideways,
):
    robot = pl.load_robot(five_bar_sideways)
    q = robot.pose("upright")
    assert robot.singularity_measure(q) < 1e-9
    eq = dynamics_of(robot).equilibrium(q, check=False)
    assert not eq.holds and eq.residual > 1e3 * eq.tolerance
    with pytest.raises(EquilibriumError, match=r"no action holds it at rest") as info:
        dynamics_of(robot).equilibrium(q)
    err = info.value
    assert err.residual == pytest.approx(eq.residual) and err.tolerance == eq.tolerance
    assert np.linalg.norm(err.motion) == pytest.approx(1.0)
    assert "end effector along (-1.00, 0.00, 0.00)" in str(err)  # along gravity, -x


def test_holding_equilibrium_names_the_pose_residual_and_motion(five_bar_sideways):
    robot = pl.load_robot(five_bar_sideways)
    with pytest.raises(EquilibriumError, match=r"pose 'upright'.*leaves 17\.3 rad/s\^2"):
        pl.holding_equilibrium(robot, "upright")
    assert pl.holding_equilibrium(robot, "home").holds  # away from the singularity it holds


def test_the_tolerance_is_relative_to_the_free_fall(five_bar):
    x = five_bar.state(five_bar.pose("home"))
    fall = np.linalg.norm(dynamics_of(five_bar).g(x, np.zeros(2))[4:])
    assert dynamics_of(five_bar).holding_tolerance(x) == pytest.approx(EQUILIBRIUM_TOL * fall)


def test_fixed_point_lqr_refuses_a_pose_no_action_holds(five_bar_sideways):
    robot = pl.load_robot(five_bar_sideways)
    eq = dynamics_of(robot).equilibrium(robot.pose("upright"), check=False)
    with pytest.raises(EquilibriumError, match="no action holds"):
        pl.FixedPointLQR(robot, eq)


def test_fixed_point_lqr_refuses_an_action_that_does_not_hold_or_a_moving_state(five_bar):
    eq = pl.holding_equilibrium(five_bar, "home")
    with pytest.raises(ControllerError, match="u0 does not hold x0"):
        pl.FixedPointLQR(five_bar, eq.x, eq.u + 1.0)
    moving = eq.x.copy()
    moving[4:] = 0.1
    with pytest.raises(ControllerError, match="not at rest"):
        pl.FixedPointLQR(five_bar, moving, eq.u)


def test_check_json_says_the_pose_does_not_hold_and_gives_no_lqr(capsys, five_bar_sideways):
    assert main(["check", str(five_bar_sideways), "--pose", "upright", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    eq = out["equilibrium"]
    assert eq["holds"] is False and eq["u0"] is None and out["lqr"] is None
    assert "no action holds" in eq["diagnosis"] and eq["acceleration_residual"] > eq["tolerance"]
    assert out["effort"]["holding"] is None


def test_check_json_always_has_holds(capsys):
    assert main(["check", str(FIVE_BAR), "--pose", "upright", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["equilibrium"]["holds"] is True


def test_stabilize_refuses_a_pose_no_action_holds_in_one_line(five_bar_sideways, tmp_path):
    proc = run_cli(
        "stabilize", str(five_bar_sideways), "--pose", "upright", "--duration", "1",
        "--out", str(tmp_path),
    )  # fmt: skip
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.startswith("parallel-lqr")]
    assert len(lines) == 1 and "no action holds" in lines[0] and "pose 'upright'" in lines[0]
    assert "recovered" not in proc.stdout


# --------------------------------------------------- stabilizability hints
def test_the_preload_hint_names_a_tested_preload_that_works(five_bar):
    eq = pl.holding_equilibrium(five_bar, "upright", preload=0.0)
    with pytest.raises(
        NotStabilizableError, match=r"Preload \[0\.0\] N m leaves it so, \["
    ) as info:
        pl.FixedPointLQR(five_bar, eq)
    s = float(str(info.value).split("leaves it so, [")[1].split("]")[0])
    assert np.all(
        pl.FixedPointLQR(five_bar, pl.holding_equilibrium(five_bar, "upright", s)).result.poles.real
        < 0
    )


@pytest.fixture(scope="module")
def with_idle_pendulum(tmp_path_factory) -> pl.ParallelRobot:
    return pl.load_robot(
        make_five_bar_variant(tmp_path_factory.mktemp("pendulum"), extra_pendulum=True)
    )


def test_no_preload_is_suggested_when_no_member_of_the_family_helps(with_idle_pendulum):
    eq = pl.holding_equilibrium(with_idle_pendulum, "upright")  # the YAML's non-zero preload
    assert eq.family_dim == 1 and eq.preload[0] != 0
    with pytest.raises(NotStabilizableError, match="No preload helps") as info:
        pl.FixedPointLQR(with_idle_pendulum, eq)
    message = str(info.value)
    assert "tried on the 1-parameter holding family" in message and "another pose" in message
    assert "pendulum_hinge" in message  # the joint an actuator could go on
    assert "use a non-zero preload" not in message


def test_a_unique_holding_action_gets_no_preload_hint(with_idle_pendulum):
    eq = pl.holding_equilibrium(with_idle_pendulum, "home")
    with pytest.raises(NotStabilizableError, match="unique, so no preload helps"):
        pl.FixedPointLQR(with_idle_pendulum, eq)


# ------------------------------------------------------------ effort limits
def test_stabilize_refuses_placeholder_effort_limits_naming_the_joints(
    five_bar_effort_one, tmp_path
):
    proc = run_cli("stabilize", str(five_bar_effort_one), "--duration", "1", "--out", str(tmp_path))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    message = proc.stderr.strip()
    assert len(message.splitlines()) == 1
    assert "q1 75 N m > 1 N m" in message and "q5 67.06 N m > 1 N m" in message
    assert "--no-effort-limit" in message


def test_no_effort_limit_runs_anyway(five_bar_effort_one, tmp_path):
    robot = pl.load_robot(five_bar_effort_one)
    with pytest.raises(EffortLimitError, match=r"--no-effort-limit \(effort_limit=False\)") as info:
        hold_run(robot, HoldOptions(duration=0.2))
    assert info.value.joints == ["q1", "q5"]
    report = hold_run(robot, HoldOptions(duration=0.2, effort_limit=False))
    assert report.diverged_at is None


def test_zero_effort_limits_are_refused_with_the_way_out(tmp_path):
    robot = pl.load_robot(make_five_bar_variant(tmp_path, effort="0"))
    with pytest.raises(EffortLimitError, match=r"q1 \(0\), q5 \(0\).*--no-effort-limit"):
        hold_run(robot, HoldOptions(duration=0.2))


def test_track_with_effort_limit_refuses_a_reference_that_needs_more(five_bar_effort_one, tmp_path):
    proc = run_cli(
        "track", str(five_bar_effort_one), "--trajectory", str(THROW), "--effort-limit",
        "--out", str(tmp_path),
    )  # fmt: skip
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert (
        "q1 " in proc.stderr
        and " > 1 N m" in proc.stderr
        and "leave out --effort-limit" in proc.stderr
    )


def test_check_reports_the_effort_margin_and_warns_on_placeholders(capsys, five_bar_effort_one):
    assert main(["check", str(five_bar_effort_one), "--pose", "home", "--json"]) == 0
    effort = json.loads(capsys.readouterr().out)["effort"]
    assert effort["limits"] == {"q1": 1.0, "q5": 1.0}
    assert effort["holding"]["q1"] == pytest.approx(18.73, abs=0.01)
    assert effort["margin"]["q1"] == pytest.approx(1.0 - effort["holding"]["q1"])
    assert effort["placeholders"] == ["q1", "q5"] and effort["exceeded"] == ["q1", "q5"]
    assert main(["check", str(five_bar_effort_one), "--pose", "home"]) == 0
    assert "q1: effort limit 1 N m looks like a placeholder" in capsys.readouterr().out


def test_real_limits_are_not_placeholders():
    effort = check_report(FIVE_BAR, "upright")["effort"]
    assert effort["placeholders"] == [] and effort["warnings"] == []
    assert min(effort["margin"].values()) > 0


# -------------------------------------------------------------------- units
def test_the_two_rpr_reports_metres_and_newtons_in_json_and_text(capsys):
    assert main(["check", "two_rpr", "--pose", "home", "--json"]) == 0
    units = json.loads(capsys.readouterr().out)["units"]
    assert units["joints"]["p1"] == {
        "position": "m", "velocity": "m/s", "acceleration": "m/s^2", "effort": "N",
    }  # fmt: skip
    assert units["joints"]["r1"]["position"] == "rad" and units["actuators"] == {
        "p1": "N",
        "p2": "N",
    }
    assert main(["check", "two_rpr", "--pose", "home"]) == 0
    text = capsys.readouterr().out
    assert "p1              0.943398 m" in text and "r1              1.012197 rad" in text
    assert "holding action   [9.22, 9.22] N, unique" in text and "N m" not in text


def test_stabilize_on_the_two_rpr_says_m_and_n_in_text_json_and_figures(capsys, tmp_path):
    assert (
        main(["stabilize", "two_rpr", "--pose", "home", "--duration", "2", "--out", str(tmp_path)])
        == 0
    )
    line = capsys.readouterr().out.splitlines()[0]
    assert " m, final " in line and line.split("max action ")[1].endswith(" N")
    summary = json.loads((tmp_path / "stabilize.json").read_text())
    assert set(summary["max_error_by_unit"]) == {"rad", "m"} and set(
        summary["max_action_by_unit"]
    ) == {"N"}
    res = pl.SimulationResult.load(tmp_path / "hold_lqr.npz")
    assert res.joint_units == ("rad", "m", "rad", "m") and res.actuator_units == ("N", "N")
    from parallel_lqr.plotting import plot_errors

    fig = plot_errors(res, res.states[0])
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["joint error [rad | m]", "action [N]"]
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "p1 [m]" in legend and "r1 [rad]" in legend


def test_revolute_robots_keep_radians_and_newton_metres(five_bar):
    assert five_bar.actuator_units == ("N m", "N m") and set(five_bar.velocity_units()) == {"rad"}


# ---------------------------------------------------------- position limits
def test_simulation_reports_the_first_time_each_joint_leaves_its_limits():
    robot = pl.load_robot(TWO_RPR)
    eq = pl.holding_equilibrium(robot, "home")
    drop = pl.SimulationOptions(raise_on_divergence=False)
    res = pl.simulate(robot, lambda x, t: np.zeros(2), eq.x, 1.0, drop)  # unactuated: it falls
    events = res.limit_events
    assert events and len({e["joint"] for e in events}) == len(events)  # once per joint
    first = events[0]
    lo, hi = robot.position_limits()[first["joint"]]
    assert not lo <= first["value"] <= hi and (first["lower"], first["upper"]) == (lo, hi)
    k = int(np.searchsorted(res.times, first["time"]))
    j = robot.joint_names.index(first["joint"])
    assert lo <= res.states[k - 1, j] <= hi  # inside one sample earlier: the first crossing
    assert res.diverged_at is None


def test_stopping_at_joint_limits_ends_the_run_there():
    robot = pl.load_robot(TWO_RPR)
    eq = pl.holding_equilibrium(robot, "home")
    stop = pl.SimulationOptions(raise_on_divergence=False, joint_limits="stop")
    res = pl.simulate(robot, lambda x, t: np.zeros(2), eq.x, 1.0, stop)
    assert res.diverged_at == res.limit_events[0]["time"] == res.times[-1]
    with pytest.raises(pl.DynamicsError, match="joint_limits must be"):
        pl.simulate(
            robot, lambda x, t: np.zeros(2), eq.x, 0.1, pl.SimulationOptions(joint_limits="x")
        )


def test_position_limits_come_from_the_urdf():
    limits = pl.load_robot(TWO_RPR).position_limits()
    assert limits["p1"] == (0.3, 1.5) and limits["r1"] == (-6.2832, 6.2832)


# ------------------------------------------------------------ no silent fall
def _poses() -> list[tuple[Path, str | None]]:
    out: list[tuple[Path, str | None]] = []
    for path in pl.shipped_robots().values():
        robot = pl.load_robot(path)
        out += [(path, p) for p in robot.pose_names] or [(path, None)]
    return out


UNHOLDABLE = ("two_rpr", "collinear")


@pytest.mark.parametrize("path, pose", _poses(), ids=lambda v: str(getattr(v, "stem", v)))
def test_no_silent_fall_on_the_shipped_poses(path, pose, capsys, tmp_path):
    report = check_report(path, pose)
    eq = report["equilibrium"]
    if eq["holds"]:
        assert eq["acceleration_residual"] <= eq["tolerance"] and report["lqr"] is not None
        assert (path.stem, pose) != UNHOLDABLE
        return
    assert (path.stem, pose) == UNHOLDABLE
    _assert_silent_about_holding(capsys, tmp_path, str(path), pose)


def test_no_silent_fall_at_deliberately_unholdable_poses(capsys, five_bar_sideways, tmp_path):
    _assert_silent_about_holding(capsys, tmp_path, str(five_bar_sideways), "upright")
    # the 2-RPR with its legs collinear at other places on the singular line
    robot = pl.load_robot(TWO_RPR)
    for x_p in (-0.2, 0.3):
        q = robot.configuration({"r1": 0.0, "p1": 0.5 + x_p, "r2": np.pi, "p2": 0.5 - x_p})
        with pytest.raises(EquilibriumError):
            pl.holding_equilibrium(robot, q)
        with pytest.raises(EquilibriumError):
            pl.FixedPointLQR(robot, dynamics_of(robot).equilibrium(q, check=False))


def _assert_silent_about_holding(capsys, tmp_path: Path, robot: str, pose: str | None) -> None:
    args = ["check", robot] + (["--pose", pose] if pose else [])
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "holding action   none:" in text
    for claim in ("holding action   [", "LQR action", "preload [", "closed-loop", "poles"):
        assert claim not in text
    assert main([*args, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["equilibrium"]["holds"] is False and out["lqr"] is None
    assert out["equilibrium"]["u0"] is None
    assert (
        main(
            ["stabilize", robot, "--duration", "0.5", "--out", str(tmp_path / "out")]
            + (["--pose", pose] if pose else [])
        )
        == 2
    )
    err = capsys.readouterr()
    assert "no action holds" in err.err and "recovered" not in err.out
    out = tmp_path / "out"
    assert not out.exists() or not any(out.iterdir())  # refused before writing anything


def test_trajectory_lqr_says_whether_the_reference_ends_held(five_bar):
    eq = pl.holding_equilibrium(five_bar, "home")
    times = np.linspace(0.0, 0.2, 21)
    states = np.tile(eq.x, (times.size, 1))
    held = pl.Trajectory(times, states, np.tile(eq.u, (times.size, 1)))
    assert pl.TrajectoryLQR(five_bar, held).result.final_holds is True
    dropped = pl.Trajectory(times, states, np.tile(eq.u + 5.0, (times.size, 1)))
    assert pl.TrajectoryLQR(five_bar, dropped).result.final_holds is False


def test_tracking_figures_label_the_two_rpr_axes_in_rad_and_m():
    from parallel_lqr.plotting import plot_tracking

    robot = pl.load_robot(TWO_RPR)
    eq = pl.holding_equilibrium(robot, "home")
    res = pl.simulate(robot, pl.FixedPointLQR(robot, eq), eq.x, 0.05)
    fig = plot_tracking({"LQR": res}, res.times, res.states)
    assert fig.axes[0].get_ylabel() == "joint position [rad | m]"
    assert "p2 [m]" in [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
