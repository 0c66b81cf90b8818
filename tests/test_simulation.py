"""The closed-loop simulator on short runs: drift, timing, saturation, divergence, files."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import SimulationDiverged
from parallel_lqr.ct import ComputedTorque
from parallel_lqr.dynamics import dynamics_of
from parallel_lqr.hold import HoldOptions, hold_run
from parallel_lqr.lqr import FixedPointLQR
from parallel_lqr.plant import PinocchioPlant
from parallel_lqr.preload import holding_equilibrium
from parallel_lqr.simulation import (
    Disturbance,
    SimulationOptions,
    SimulationResult,
    paper_disturbances,
    partial_result,
    simulate,
)


def test_free_motion_keeps_energy_and_stays_on_the_manifold(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))
    res = simulate(five_bar, lambda x, t: np.zeros(2), x0, 2.0, SimulationOptions(rate=1000))
    energy = np.array([dynamics_of(five_bar).energy(x) for x in res.states])
    assert np.abs(energy - energy[0]).max() < 1e-4 * abs(energy[0])  # RK4 + projection at 1 ms
    assert res.residuals.max() < 1e-6  # drift of one step before projection
    assert max(np.linalg.norm(five_bar.state_constraint(x)) for x in res.states) < 1e-10


def test_paper_disturbances_follow_the_protocol():
    pushes = paper_disturbances(30.0, seed=3)
    assert len(pushes) == 10
    assert [p.start for p in pushes] == pytest.approx([1.5 + 3 * i for i in range(10)])
    assert all(p.duration == 0.2 and -15 < p.force[0] < 0 and p.force[1] == 0 for p in pushes)
    assert paper_disturbances(30.0, seed=3) == pushes


def test_forces_act_exactly_in_their_windows(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    push = Disturbance(0.05, 0.03, (-4.0, 0.0, 0.0))
    res = simulate(
        five_bar, FixedPointLQR(five_bar, eq), eq.x, 0.12, SimulationOptions(disturbances=[push])
    )
    active = res.forces[:, 0] != 0
    assert res.times[active][0] == pytest.approx(0.05)
    assert res.times[active][-1] == pytest.approx(0.079)
    assert active.sum() == 30


def test_saturation_clips_and_is_reported(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    res = simulate(
        five_bar,
        lambda x, t: eq.u + 500.0,
        eq.x,
        0.05,
        SimulationOptions(effort_limit=True, raise_on_divergence=False),
    )
    assert res.saturated
    assert np.abs(res.actions).max() <= 150.0
    assert res.events[0]["kind"] == "saturation" and res.events[0]["time"] == 0.0


def test_divergence_stops_the_run_and_keeps_the_data(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    with pytest.raises(SimulationDiverged, match="diverged at t =") as info:
        simulate(
            five_bar,
            lambda x, t: np.array([4000.0, -4000.0]),
            eq.x,
            2.0,
            SimulationOptions(speed_limit=20.0),
        )
    partial = info.value.result
    assert partial.diverged_at is not None and 0 < partial.times[-1] < 2.0
    assert np.all(np.isfinite(partial.states))


def test_record_round_trips_through_npz_and_csv(five_bar, tmp_path):
    eq = holding_equilibrium(five_bar, "home")
    res = simulate(
        five_bar,
        FixedPointLQR(five_bar, eq),
        eq.x,
        0.05,
        SimulationOptions(disturbances=[Disturbance(0.0, 0.02, (1.0, 0, 0))]),
    )
    back = SimulationResult.load(res.save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(back.states, res.states)
    assert back.disturbances == res.disturbances and back.joint_names == res.joint_names
    table = np.loadtxt(res.save(tmp_path / "run.csv"), delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 1:9], res.states)
    assert (tmp_path / "run.csv").read_text().startswith("t,q:q1,q:q2")


def test_model_error_noise_and_delay_are_applied(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    ctrl = FixedPointLQR(five_bar, eq)
    heavy = five_bar.scaled(1.2)
    assert dynamics_of(heavy).energy(eq.x) == pytest.approx(
        1.2 * dynamics_of(five_bar).energy(eq.x)
    )
    res = simulate(
        five_bar,
        ctrl,
        eq.x,
        0.5,
        SimulationOptions(noise=1e-3, delay=1),
        plant=PinocchioPlant(heavy),
    )
    # no integral action: a 20 % heavier plant sags by a bounded offset (about 0.1 rad)
    assert np.abs(res.states[-1, :4] - eq.x[:4]).max() < 0.2
    assert np.abs(res.commanded[1:] - res.commanded[:-1]).max() > 0  # noise reaches the law


def test_length_scaled_plant_keeps_the_pose_assembled_and_scales_the_geometry(five_bar):
    q = five_bar.pose("upright")
    big = five_bar.scaled(length=1.1)
    assert np.linalg.norm(big.residual(q)) < 1e-12
    np.testing.assert_allclose(
        big.frame_position("end_effector", q),
        1.1 * five_bar.frame_position("end_effector", q),
        atol=1e-12,
    )
    # potential energy at rest: m g y scales with length
    x = five_bar.state(q)
    assert dynamics_of(big).energy(x) == pytest.approx(1.1 * dynamics_of(five_bar).energy(x))
    report = hold_run(five_bar, HoldOptions(duration=4.0, length_scale=1.05))
    assert report.result.diverged_at is None and report.offset > 0


def test_case_a_short_run_recovers_with_lqr_and_ct_torques_explode(five_bar):
    options = HoldOptions(duration=4.0, seed=1)
    report = hold_run(five_bar, options)
    assert report.recovered and report.final_error < 1e-3
    assert report.max_residual < 1e-6
    ct = hold_run(five_bar, HoldOptions(duration=4.0, seed=1, controller="ct"))
    assert not ct.recovered
    assert ct.max_commanded_action > 1e6 and ct.saturated


def test_computed_torque_holds_home_away_from_singularities(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    x0 = eq.x.copy()
    x0[0] += 0.02
    res = simulate(five_bar, ComputedTorque(five_bar, eq.x), x0, 1.0)
    assert np.abs(res.states[-1, :4] - eq.x[:4]).max() < 1e-3


def test_default_preload_recovers_a_15n_push_at_upright(five_bar):
    eq = holding_equilibrium(five_bar, "upright")
    assert eq.preload[0] > 50  # from the YAML: half the effort limit
    push = Disturbance(0.1, 0.2, (-15.0, 0.0, 0.0))
    res = simulate(
        five_bar,
        FixedPointLQR(five_bar, eq),
        eq.x,
        2.5,
        SimulationOptions(disturbances=[push], effort_limit=True),
    )
    assert np.abs(res.states[-1, :4] - eq.x[:4]).max() < 1e-3


class _Fails:
    """A controller holding zero torque that raises ``error`` once t reaches ``at``."""

    def __init__(self, error: BaseException, at: float) -> None:
        self.error, self.at = error, at

    def __call__(self, x, t):
        if t >= self.at - 1e-12:
            raise self.error
        return np.zeros(2)


@pytest.mark.parametrize(
    "error", [RuntimeError("gain table missing"), KeyboardInterrupt()], ids=["raises", "ctrl-c"]
)
def test_a_stopped_simulation_attaches_the_record_so_far(five_bar, error):
    x0 = five_bar.state(five_bar.pose("home"))
    with pytest.raises(type(error)) as info:
        simulate(five_bar, _Fails(error, 0.05), x0, 1.0, SimulationOptions(rate=1000))
    res = partial_result(info.value)
    assert res is not None and info.value.partial_result is res
    assert res.times.size == 51 and res.times[-1] == pytest.approx(0.05)
    assert res.states.shape == (51, five_bar.nx) and np.all(np.isfinite(res.states))
    assert res.actions.shape == (51, 2) and res.residuals.max() < 1e-6
    assert res.events[-1]["kind"] == "interrupted"
    assert res.events[-1]["reason"].startswith(type(error).__name__)
    assert any("partial_result" in note for note in info.value.__notes__)
    free = simulate(five_bar, lambda x, t: np.zeros(2), x0, 0.05, SimulationOptions(rate=1000))
    assert np.allclose(res.states, free.states)  # the same run, cut where it stopped


def test_an_exception_that_takes_no_attributes_still_propagates(five_bar):
    x0 = five_bar.state(five_bar.pose("home"))

    class Frozen(Exception):
        __slots__ = ()

        def __setattr__(self, name, value):
            raise AttributeError(name)

    with pytest.raises(Frozen):
        simulate(five_bar, _Fails(Frozen(), 0.01), x0, 0.1, SimulationOptions(rate=1000))


def test_limit_events_are_the_first_crossings_in_step_order_before_that_steps_events():
    import parallel_lqr as pl

    robot = pl.load_robot(pl.robot_path("two_rpr"))
    eq = pl.holding_equilibrium(robot, "home")
    # a falling robot whose commanded action saturates and unsaturates as it goes
    options = pl.SimulationOptions(raise_on_divergence=False, effort_limit=1.0)
    run = pl.simulate(
        robot, lambda x, t: np.sin(40 * t) * np.array([3.0, -2.0]), eq.x, 1.0, options
    )
    ranges = robot.position_limits()
    expected, seen = [], set()
    others = [e for e in run.events if e["kind"] != "position_limit"]
    assert any(e["kind"] == "saturation" for e in others) and len(run.limit_events) >= 2
    # the loop as it was: at each step, the limits first, then that step's other events
    for k, t in enumerate(run.times):
        for name, (lo, hi) in ranges.items():
            value = run.states[k, robot.model.joints[robot.model.getJointId(name)].idx_q]
            if name not in seen and not lo <= value <= hi:
                seen.add(name)
                expected.append(
                    {
                        "time": float(t),
                        "kind": "position_limit",
                        "joint": name,
                        "value": float(value),
                        "lower": lo,
                        "upper": hi,
                    }
                )
        expected += [e for e in others if e["time"] == t]
    expected += [e for e in others if e["time"] not in set(run.times.tolist())]
    assert run.events == expected


def test_pushes_act_exactly_on_the_steps_their_window_covers(five_bar):
    class Asked(Disturbance):  # a subclass: asked at each step, as the loop always did
        pass

    windows = [
        Disturbance(0.0105, 0.0033, (1.0, 0.0, 0.0)),
        Disturbance(0.012, 0.003, (0.0, 2.0, 0.0)),
    ]
    x0 = five_bar.state(five_bar.pose("home"))
    runs = [
        simulate(five_bar, lambda x, t: np.zeros(2), x0, 0.03, SimulationOptions(disturbances=w))
        for w in (windows, [Asked(d.start, d.duration, d.force) for d in windows])
    ]
    expected = np.zeros_like(runs[0].forces)
    for k in range(runs[0].times.size - 1):
        for d in windows:
            if d.active(k * 0.001 + 1e-12):
                expected[k] += d.force
    np.testing.assert_array_equal(runs[0].forces, expected)
    np.testing.assert_array_equal(runs[1].forces, expected)
    np.testing.assert_array_equal(runs[0].states, runs[1].states)
