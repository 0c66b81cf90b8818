"""Robustness campaigns: seeded trials, sweeps, the CSV written row by row, resuming,
interrupts, and the same table from one process, two processes and a Dask cluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from parallel_lqr.campaigns import (
    CampaignError,
    Sweep,
    campaign_trials,
    read_table,
    recovery_map,
    run_campaign,
    summary,
)
from parallel_lqr.hold import HoldOptions
from parallel_lqr.plotting import plot_recovery_map, save_figure
from parallel_lqr.track import TrackOptions

from .conftest import FIVE_BAR, ROOT

# short runs with one push (at 1 s), so that a trial takes about a second
SHORT = HoldOptions(duration=3.0, period=2.0)
GRID = (Sweep.parse("disturbance-max=5:45:3"), Sweep.parse("noise=0:0.002:3"))


def test_a_sweep_is_read_from_name_low_high_count():
    sweep = Sweep.parse("mass-scale=0.8:1.2:5")
    assert (sweep.name, sweep.low, sweep.high, sweep.count) == ("mass-scale", 0.8, 1.2, 5)
    np.testing.assert_allclose(sweep.values, [0.8, 0.9, 1.0, 1.1, 1.2])
    assert Sweep.parse("noise=0:0:1").values == (0.0,)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("mass-scale", "expected NAME=LO:HI:N"),
        ("mass-scale=0.8:1.2", "expected NAME=LO:HI:N"),
        ("mass-scale=a:1.2:3", "LO, HI and N must be numbers"),
        ("mass-scale=0.8:inf:3", "LO and HI must be finite"),
        ("mass-scale=0.8:1.2:2.5", "N must be a whole number >= 1"),
        ("mass-scale=0.8:1.2:0", "N must be a whole number >= 1"),
    ],
)
def test_a_malformed_sweep_is_refused_with_the_expected_form(text, message):
    with pytest.raises(CampaignError, match=message):
        Sweep.parse(text)


def test_trials_cover_the_grid_with_the_same_seeds_at_every_point():
    trials = campaign_trials("hold", FIVE_BAR, replace(SHORT, seed=7), 2, GRID, ("lqr", "ct"))
    assert len(trials) == 3 * 3 * 2 * 2
    assert [t.index for t in trials] == list(range(len(trials)))
    points = {t.params for t in trials}
    assert len(points) == 9
    for point in points:
        mine = [t for t in trials if t.params == point]
        assert sorted((t.controller, t.seed) for t in mine) == [
            ("ct", 7),
            ("ct", 8),
            ("lqr", 7),
            ("lqr", 8),
        ]


def test_sweeps_the_case_does_not_have_are_refused():
    with pytest.raises(CampaignError, match="mass-scale: not an option of test case B.*"):
        campaign_trials(
            "track", FIVE_BAR, TrackOptions(), 1, [Sweep.parse("mass-scale=1:2:2")], ("lqr",), "r"
        )
    with pytest.raises(CampaignError, match="delay takes whole numbers"):
        campaign_trials("hold", FIVE_BAR, SHORT, 1, [Sweep.parse("delay=0:1:3")])
    with pytest.raises(CampaignError, match="a sweep is given twice"):
        campaign_trials("hold", FIVE_BAR, SHORT, 1, [GRID[0], GRID[0]])
    with pytest.raises(CampaignError, match="trials must be at least 1, got 0"):
        campaign_trials("hold", FIVE_BAR, SHORT, 0)


@pytest.fixture(scope="module")
def grid_trials():
    return campaign_trials("hold", FIVE_BAR, SHORT, 1, GRID)


@pytest.fixture(scope="module")
def one_process_table(grid_trials, tmp_path_factory):
    """The 3 x 3 sweep run in this process, the reference every other way must equal."""
    path = tmp_path_factory.mktemp("one") / "campaign.csv"
    run_campaign(grid_trials, path, workers=1)
    return path.read_text()


@pytest.mark.slow
def test_two_local_processes_give_the_same_table_as_one(grid_trials, one_process_table, tmp_path):
    result = run_campaign(grid_trials, tmp_path / "campaign.csv", workers=2)
    assert result.ran == 9 and len(result.rows) == 9
    assert result.path.read_text() == one_process_table


@pytest.mark.slow
def test_a_two_worker_dask_cluster_gives_the_same_csv_as_the_local_run(
    grid_trials, one_process_table, tmp_path
):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",  # every server of the cluster on loopback only
        dashboard_address="127.0.0.1:0",
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        result = run_campaign(grid_trials, tmp_path / "campaign.csv", scheduler=address)
    assert result.path.read_text() == one_process_table


def test_the_table_reads_back_and_maps_the_recovery_rate(grid_trials, one_process_table, tmp_path):
    path = tmp_path / "campaign.csv"
    path.write_text(one_process_table)
    rows = read_table(path)
    assert [r["index"] for r in rows] == list(range(9))
    assert {type(r["recovered"]) for r in rows} == {bool}
    axes, rates = recovery_map(rows, GRID)
    assert rates.shape == (3, 3) and np.all((rates == 0) | (rates == 1))
    np.testing.assert_allclose(axes[0], [5, 25, 45])
    expected = [[r["recovered"] for r in rows if r["disturbance-max"] == f] for f in axes[0]]
    np.testing.assert_array_equal(rates, np.array(expected, dtype=float))
    # gentle pushes are recovered everywhere, and the summary counts what the rows say
    assert rates[0].tolist() == [1.0, 1.0, 1.0]
    rep = summary(rows)
    assert rep["trials"] == 9
    assert rep["recovery_rate"] == pytest.approx(np.mean([r["recovered"] for r in rows]))
    files = save_figure(
        plot_recovery_map(axes, rates, ["disturbance-max", "noise"]), tmp_path / "m"
    )
    assert files[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_campaign_cut_short_is_resumed_to_the_same_table(
    grid_trials, one_process_table, tmp_path
):
    path = tmp_path / "campaign.csv"
    header, *rows = one_process_table.splitlines(keepends=True)
    # four rows in arrival order, and a fifth cut in the middle by a hard kill
    path.write_text(header + rows[5] + rows[1] + rows[7] + rows[0] + rows[3][:17])
    result = run_campaign(grid_trials, path, workers=1, resume=True)
    assert result.ran == 5
    assert path.read_text() == one_process_table


def test_an_existing_table_is_not_overwritten_and_a_foreign_one_is_not_resumed(
    grid_trials, tmp_path
):
    path = tmp_path / "campaign.csv"
    path.write_text("index,controller,seed,recovered\n")
    with pytest.raises(CampaignError, match="exists: pass --resume"):
        run_campaign(grid_trials, path, workers=1)
    with pytest.raises(CampaignError, match="columns .* are not those of this campaign"):
        run_campaign(grid_trials, path, workers=1, resume=True)
    assert path.read_text() == "index,controller,seed,recovered\n"
    other = campaign_trials("hold", FIVE_BAR, replace(SHORT, seed=3), 1, GRID)
    good = tmp_path / "good.csv"
    header = ",".join(
        ["index", "controller", "seed", "disturbance-max", "noise", "recovered"]
        + ["max_error", "final_error", "max_action", "diverged_at"]
    )
    good.write_text(header + "\n0,lqr,0,5.0,0.0,1,0.1,0.0,1.0,\n")
    with pytest.raises(CampaignError, match="line 2: trial 0 does not match this campaign"):
        run_campaign(other, good, workers=1, resume=True)


# ------------------------------------------------------------ interrupts
def _children(pid: int) -> set[int]:
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.fixture(scope="module")
def uninterrupted_cli_table(tmp_path_factory):
    """What ``stabilize --duration 2 --trials 8`` writes when nothing stops it."""
    path = tmp_path_factory.mktemp("cli") / "campaign.csv"
    run_campaign(campaign_trials("hold", FIVE_BAR, HoldOptions(duration=2.0), 8), path, workers=1)
    return path.read_text()


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "parallel_lqr", *args]


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_keeps_the_finished_trials_and_leaves_no_worker_behind(
    signum, status, uninterrupted_cli_table, tmp_path
):
    out = tmp_path / "run"
    args = ["stabilize", str(FIVE_BAR), "--duration", "2", "--trials", "8", "--workers", "2"]
    args += ["--out", str(out), "--json"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        _cli(*args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    table = out / "hold_campaign.csv"
    deadline = time.monotonic() + 240
    workers: set[int] = set()
    while time.monotonic() < deadline:
        workers |= _children(proc.pid)
        if table.exists() and len(table.read_text().splitlines()) >= 3:  # header + 2 rows
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    workers |= _children(proc.pid)
    assert workers, "the campaign started no worker process"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert "campaign interrupted with" in err and "--resume" in err
    assert "Traceback" not in err
    for pid in workers:
        assert not _alive(pid), f"worker {pid} survived the {signum.name}"
    rows = read_table(table)
    assert 2 <= len(rows) < 8
    assert len({r["index"] for r in rows}) == len(rows)
    # resumed, it gives the table of an uninterrupted run in this process
    done = subprocess.run(_cli(*args, "--resume"), capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert table.read_text() == uninterrupted_cli_table


@pytest.mark.parametrize(
    ("name", "error", "action"), [("five_bar", "rad", "N m"), ("two_rpr", "rad | m", "N")]
)
def test_the_campaign_summary_line_takes_the_units_of_the_joint_types(
    name, error, action, tmp_path, capsys
):
    from parallel_lqr.cli import main

    status = main(
        [
            "stabilize", name, "--trials", "1", "--workers", "1", "--duration", "2",
            "--out", str(tmp_path),
        ]
    )  # fmt: skip
    assert status == 0
    line = capsys.readouterr().out.splitlines()[0]
    assert line.startswith("lqr: recovery rate 100.0% over 1 trials, peak error median ")
    assert f" {error} (p95 " in line and line.endswith(f" {action}")
    saved = json.loads((tmp_path / "stabilize.json").read_text())
    assert saved["units"] == {"error": error, "action": action}
