"""The command line: JSON contracts, and exit status 2 with no traceback on bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from parallel_lqr.cli import main

from .conftest import FIVE_BAR, ROOT


def run_json(capsys, *args):
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def test_check_home_json(capsys):
    out = run_json(capsys, "check", str(FIVE_BAR), "--pose", "home", "--json")
    assert {
        "name",
        "nq",
        "nv",
        "nu",
        "n_constraints",
        "constraint_rank",
        "state_dim",
        "pose",
        "configuration",
        "residual",
        "singularity_measure",
    } <= set(out)
    assert (out["nq"], out["nu"], out["constraint_rank"], out["state_dim"]) == (4, 2, 2, 4)
    assert out["residual"] < 1e-10 and out["singularity_measure"] > 0.1
    assert (
        out["equilibrium"]["unique"] is True and out["equilibrium"]["acceleration_residual"] < 1e-9
    )
    assert all(re < 0 for re, _ in out["lqr"]["closed_loop_poles"])


def test_check_upright_json_reports_the_singularity_and_the_family(capsys):
    out = run_json(capsys, "check", str(FIVE_BAR), "--pose", "upright", "--json")
    assert out["singularity_measure"] < 1e-6
    eq = out["equilibrium"]
    assert eq["unique"] is False and eq["family_dim"] == 1
    assert abs(eq["u0"][0] + eq["u0"][1]) < 1e-9  # minimum norm: symmetric torques
    lqr = out["lqr"]
    assert lqr["preload"][0] > 50 and lqr["controllability_margin"] > 0
    assert any(re > 0 for re, _ in lqr["open_loop_poles"])
    assert all(re < 0 for re, _ in lqr["closed_loop_poles"])
    assert lqr["weights"] == {"k_q": 300.0, "k_v": 10.0, "k_u": 2.0}


def test_check_text_output(capsys):
    assert main(["check", str(FIVE_BAR)]) == 0
    assert "d_X = 4" in capsys.readouterr().out


@pytest.mark.parametrize(
    "args, message",
    [
        (["check", "missing.yaml"], "missing.yaml: file not found"),
        (["check", str(FIVE_BAR), "--pose", "sideways"], "no pose named 'sideways'"),
    ],
)
def test_bad_input_exits_2_without_traceback(args, message):
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", *args], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr


def test_bad_yaml_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("urdf: [\n")
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", "check", str(bad)], capture_output=True, text=True
    )
    assert proc.returncode == 2 and "invalid YAML" in proc.stderr and "Traceback" not in proc.stderr


def test_stabilize_short_run_writes_plot_record_and_json(capsys, tmp_path):
    out = run_json(
        capsys, "stabilize", str(FIVE_BAR), "--duration", "4", "--out", str(tmp_path), "--json"
    )
    assert out["recovered"] is True and out["final_error"] < 1e-3
    assert {"max_error", "max_action", "max_residual", "disturbances", "rate"} <= set(out)
    assert out["disturbances"][0][:2] == [1.5, 0.2]
    for name in ("hold_lqr.png", "hold_lqr.svg", "hold_lqr.npz", "hold_lqr.csv", "stabilize.json"):
        assert (tmp_path / name).stat().st_size > 0


def test_stabilize_text_says_the_errors_leave_the_idle_joints_out(capsys, tmp_path):
    robot = ROOT / "tests" / "data" / "rssr_skew.yaml"
    args = ["stabilize", str(robot), "--no-effort-limit", "--duration", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "lqr: recovered=True" in out
    assert "errors over the joints that take no part in the 1 idle motion(s)" in out


def test_track_json_lqr_tracks_ct_is_lost_at_the_first_crossing(capsys, tmp_path):
    out = run_json(capsys, "track", str(FIVE_BAR), "--out", str(tmp_path), "--json")
    lqr, ct = out["lqr"], out["ct"]
    assert lqr["tracked"] is True and ct["tracked"] is False
    crossings = lqr["singularity_crossings"]
    assert len(crossings) >= 2 and crossings == ct["singularity_crossings"]
    assert crossings[0] <= ct["diverged_at"] < crossings[1]  # CT is lost at the first crossing
    assert ct["max_commanded_action"] > 1e5 and lqr["max_action"] < 150.0
    assert lqr["final_error"] < 1e-2
    for name in ("track.png", "track.svg", "track_lqr.npz", "track_ct.csv", "track.json"):
        assert (tmp_path / name).stat().st_size > 0


def test_plan_refuses_a_robot_the_task_is_not_for(tmp_path):
    other = FIVE_BAR.parents[1] / "four_bar" / "four_bar.yaml"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "plan",
            str(other),
            "--out",
            str(tmp_path / "t.npz"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "throw_task needs the five-bar" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_track_with_a_missing_trajectory_exits_2(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "parallel_lqr",
            "track",
            str(FIVE_BAR),
            "--trajectory",
            str(tmp_path / "none.npz"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "none.npz: file not found" in proc.stderr


def test_track_does_not_take_a_reference_made_for_another_robot_in_its_folder(tmp_path):
    # five_bar_ball lives beside the five-bar, whose throw.npz has 8 states per knot
    # against its 13: the default reference must be refused by name, not by size.
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", "track", "five_bar_ball", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert "for five_bar_ball (throw.npz is five_bar's)" in proc.stderr
    assert "parallel-lqr plan five_bar_ball" in proc.stderr
    assert not any(tmp_path.iterdir())


def test_stabilize_campaign_reports_the_recovery_rate(capsys, tmp_path):
    out = run_json(
        capsys,
        "stabilize",
        str(FIVE_BAR),
        "--duration",
        "3",
        "--trials",
        "3",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert out["trials"] == 3 and out["recovery_rate"] == 1.0 and out["failed_seeds"] == []
    assert 0 < out["max_error"]["median"] <= out["max_error"]["p95"] <= out["max_error"]["max"]


def test_track_campaign_reports_each_controllers_success_rate(capsys, tmp_path):
    out = run_json(
        capsys, "track", str(FIVE_BAR), "--trials", "2", "--out", str(tmp_path), "--json"
    )
    assert out["lqr"]["success_rate"] == 1.0 and out["ct"]["success_rate"] == 0.0
    assert out["ct"]["failed_seeds"] == [0, 1]


def test_a_sweep_writes_the_table_and_the_robustness_map(capsys, tmp_path):
    out = run_json(
        capsys,
        "stabilize",
        str(FIVE_BAR),
        "--duration",
        "3",
        "--trials",
        "1",
        "--sweep",
        "disturbance-max=5:10:2",
        "--workers",
        "1",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert out["trials"] == 2 and out["map"]["sweeps"] == {"disturbance-max": [5.0, 10.0]}
    assert out["map"]["rate"] == [1.0, 1.0]
    assert (tmp_path / "hold_campaign.csv").read_text().count("\n") == 3
    assert (tmp_path / "robustness_lqr.png").read_bytes()[:4] == b"\x89PNG"


def test_a_bad_sweep_ends_with_one_line_and_status_2(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "parallel_lqr", "stabilize", str(FIVE_BAR), "--trials", "2"]
        + ["--sweep", "mass=1:2:2", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "parallel-lqr: error: --sweep mass: not an option of test case A (stabilize); "
        "sweepable: disturbance-max, mass-scale, length-scale, noise, delay, "
        "joint-friction, armature, joint-damping, actuator-delay"
    ]


def test_unknown_joint_type_and_open_closures_exit_2_in_one_line(tmp_path):
    data = ROOT / "tests" / "data"
    bad_type = tmp_path / "bad_type.yaml"
    text = (
        (data / "rssr" / "rssr_ball.yaml").read_text().replace("ball_a: spherical", "ball_a: ball")
    )
    bad_type.write_text(text.replace("urdf: rssr.urdf", f"urdf: {data / 'rssr' / 'rssr.urdf'}"))
    urdf = (data / "many_loops" / "many_loops.urdf").read_text()
    (tmp_path / "many_loops.urdf").write_text(
        urdf.replace('<origin xyz="1.0 1.2 0"/>', '<origin xyz="2.0 1.2 0"/>')
    )
    (tmp_path / "many.yaml").write_text((data / "many_loops" / "many_loops.yaml").read_text())
    for path, message in (
        (bad_type, "key 'joint_types.ball_a': unknown joint type 'ball'; valid types are:"),
        (tmp_path / "many.yaml", "closures still open: chain3 (0.5)"),
    ):
        proc = subprocess.run(
            [sys.executable, "-m", "parallel_lqr", "check", str(path)],
            capture_output=True,
            text=True,
        )
        assert proc.returncode == 2
        assert message in proc.stderr and "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


def test_a_reader_that_stops_early_ends_the_command_quietly_as_sigpipe_does():
    """``parallel-lqr robots | grep -q five_bar``: grep leaves at its first match; the
    command then stops with SIGPIPE's status and no error line, as Unix tools do."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "parallel_lqr", "robots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # before the command writes anything
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + 13, err
    assert err.decode() == ""
