"""Plants behind simulate: the protocol, the Pinocchio plant, and what a run records."""

from __future__ import annotations

import numpy as np
import pytest

from parallel_lqr import (
    DynamicsError,
    FixedPointLQR,
    PinocchioPlant,
    Plant,
    holding_equilibrium,
    simulate,
)


class FrozenPlant:
    """A plant of another physics: it never moves (checks the loop asks only the protocol)."""

    name = "frozen"

    def __init__(self, robot):
        self.robot = robot
        self.steps = 0

    @property
    def settings(self):
        return {"frozen": True}

    def reset(self, x0):
        self.x = np.asarray(x0, dtype=float).copy()
        return self.x

    def step(self, u, external, h):
        self.steps += 1
        return self.x

    def residual(self, x):
        return 0.0

    def project(self, x):
        return x


def test_pinocchio_plant_satisfies_the_protocol(five_bar):
    assert isinstance(PinocchioPlant(five_bar), Plant)
    assert isinstance(FrozenPlant(five_bar), Plant)


def test_simulate_runs_any_plant_and_records_its_name_and_settings(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    plant = FrozenPlant(five_bar)
    run = simulate(five_bar, FixedPointLQR(five_bar, eq), eq.x, 0.02, plant=plant)
    assert plant.steps == 20 and np.all(run.states == eq.x)
    assert (run.plant, run.plant_settings) == ("frozen", {"frozen": True})
    default = simulate(five_bar, FixedPointLQR(five_bar, eq), eq.x, 0.01)
    assert default.plant == "pinocchio"
    assert default.plant_settings["integrator"] == "rk4" and default.plant_settings["substeps"] == 1


def test_plant_name_and_settings_survive_the_npz_file(five_bar, tmp_path):
    from parallel_lqr import SimulationResult

    eq = holding_equilibrium(five_bar, "home")
    run = simulate(
        five_bar,
        FixedPointLQR(five_bar, eq),
        eq.x,
        0.01,
        plant=PinocchioPlant(five_bar, substeps=2),
    )
    back = SimulationResult.load(run.save(tmp_path / "run.npz"))
    assert back.plant == "pinocchio" and back.plant_settings == run.plant_settings
    assert back.plant_settings["substeps"] == 2


def test_substeps_converge_to_the_same_motion(five_bar):
    eq = holding_equilibrium(five_bar, "home")
    x0 = eq.x.copy()
    x0[five_bar.nq :] = five_bar.project_state(np.concatenate([eq.x[: five_bar.nq], np.ones(4)]))[
        five_bar.nq :
    ]
    zero = lambda x, t: eq.u  # noqa: E731
    one = simulate(five_bar, zero, x0, 0.2)
    four = simulate(five_bar, zero, x0, 0.2, plant=PinocchioPlant(five_bar, substeps=4))
    # RK4: a 4x finer step changes the result by about its error, far below the motion
    assert np.abs(one.states[-1] - four.states[-1]).max() < 1e-6
    assert np.abs(one.states[-1] - x0).max() > 1e-2


def test_a_plant_of_other_sizes_or_type_is_refused(five_bar, tmp_path):
    from parallel_lqr import load_robot

    eq = holding_equilibrium(five_bar, "home")
    ctrl = FixedPointLQR(five_bar, eq)
    with pytest.raises(DynamicsError, match="must have the controller model's sizes"):
        simulate(five_bar, ctrl, eq.x, 0.01, plant=PinocchioPlant(load_robot("four_bar")))
    with pytest.raises(DynamicsError, match="plant must implement parallel_lqr.plant.Plant"):
        simulate(five_bar, ctrl, eq.x, 0.01, plant=five_bar)
    with pytest.raises(DynamicsError, match="options must be a SimulationOptions"):
        simulate(five_bar, ctrl, eq.x, 0.01, {"rate": 100})
    with pytest.raises(DynamicsError, match="substeps must be a positive integer"):
        PinocchioPlant(five_bar, substeps=0)
