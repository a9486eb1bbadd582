"""Closed-loop behaviour: tracking, sliding-variable convergence, the single-vehicle
face against the batch form, divergence handling, determinism and scenarios."""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.plant.model import rk4_step
from toolbox.sim.closed_loop import DIVERGENCE_RATE, simulate
from toolbox.sim.compiled import numpy_results
from toolbox.sim.controller import HeadingController
from toolbox.sim.scenarios import Prefilter, Scenario
from toolbox.sim.settings import SimulationSettings
from toolbox.sim.setup import ClosedLoop, build_closed_loop
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.settings import ObjectiveSettings
from toolbox.tuning.space import make_space


@pytest.fixture(scope="module")
def sosmc_loop() -> ClosedLoop:
    return build_closed_loop(Config())


@pytest.fixture(scope="module")
def default_run(sosmc_loop: ClosedLoop) -> tuple[list, list]:
    trajs = sosmc_loop.simulate(sosmc_loop.default_gains)
    return trajs, sosmc_loop.metrics(trajs)


def test_every_setpoint_is_tracked(default_run: tuple[list, list]) -> None:
    trajs, metrics = default_run
    for tr, m in zip(trajs, metrics, strict=True):
        assert not tr.diverged[0]
        assert abs(m["final_error_deg"][0]) < 2.0, tr.signals.name
        assert m["final_max_abs_error_deg"][0] < 2.0, tr.signals.name


def test_sliding_variable_converges(default_run: tuple[list, list]) -> None:
    trajs, _ = default_run
    for tr in trajs:
        x = np.abs(tr.traces["x"][0])
        n = x.size
        tail = x[-n // 3 :]
        # Measured x: the noise floor (heading and yaw-rate noise) is about 2e-3 rad/s.
        assert tail.max() < 0.01, f"{tr.signals.name}: x does not settle near 0"
        assert x[: n // 10].max() > 10 * tail.max(), "reaching phase starts off the surface"


@pytest.mark.parametrize("kind", ["sosmc", "fosmc", "pid"])
def test_single_vehicle_object_matches_batch(kind: str) -> None:
    loop = build_closed_loop(Config(), kind, ("setpoint2",))
    sig = loop.signals[0]
    gains = np.vstack([loop.default_gains, loop.default_gains * 1.3])
    batch = simulate(loop.model, loop.law, gains, sig)
    ctrl = HeadingController(loop.law, gains[1])
    ctrl.reset()
    x = np.zeros((1, 4))
    U = loop.model.speed
    for k in range(sig.n_steps):
        if k % sig.hold == 0:
            nz = sig.noise[k // sig.hold]
            delta_c = ctrl.step(
                x[0, 2] + nz[0],
                x[0, 1] + nz[1],
                x[0, 0] / U + nz[2],
                sig.ref[0, k],
                sig.ref[1, k],
                sig.ref[2, k],
            )
        assert x[0, 2] == batch.traces["psi"][1, k]
        x = rk4_step(loop.model, x, np.array([delta_c]), *sig.dist[:, k], sig.dt)
    assert np.array_equal(x[0], batch.final_state[1])


def test_reset_clears_the_integrator() -> None:
    loop = build_closed_loop(Config(), "sosmc", ("setpoint1",))
    ctrl = HeadingController(loop.law, loop.default_gains)
    first = [ctrl.step(0.0, 0.0, 0.0, 0.01) for _ in range(50)]
    ctrl.reset()
    again = [ctrl.step(0.0, 0.0, 0.0, 0.01) for _ in range(50)]
    assert first == again and first[0] != first[-1]


def test_diverging_candidates_are_flagged_reset_and_penalised() -> None:
    """Two candidates really diverge on the numpy path, next to a sane one.

    Candidate 1's gains overflow the command to infinity (a non-finite value);
    candidate 2 starts spinning at 30 rad/s, where explicit RK4 at dt = 0.01 s is
    unstable against the quadratic damping and |r| passes DIVERGENCE_RATE at once.
    """
    loop = build_closed_loop(Config(), "sosmc", ("setpoint1",))
    sane = [0.5, 0.5, 1.5, 1.0]
    gains = np.array([sane, [1.0, 1.0, 1e200, 1e200], sane])
    x0 = np.zeros((3, 4))
    x0[2, 1] = 30.0
    with np.errstate(all="ignore"):
        tr = simulate(loop.model, loop.law, gains, loop.signals[0], x0)
        free = rk4_step(loop.model, x0[2:], np.zeros(1), 0.0, 0.0, 0.0, loop.signals[0].dt)
        m = loop.metrics([tr])[0]
        settings = ObjectiveSettings()
        space = make_space(loop.law, loop.config.tuning, loop.default_gains, "full")
        evaluator = partial(numpy_results, loop, x0=x0)
        objective = TuningObjective(loop, space, settings, evaluator, "numpy")
        costs = objective.scenario_costs(gains)
        J = objective.combine(costs)
    assert abs(free[0, 1]) > DIVERGENCE_RATE, "the spinning start really blows up"
    assert tr.diverged.tolist() == [False, True, True]
    assert costs.diverged.tolist() == [False, True, True]
    assert np.isfinite(tr.final_state).all()
    assert np.isfinite(m["rmse_deg"]).all()
    assert J[1] == J[2] == settings.penalty
    assert 0.0 < J[0] < 10.0


def test_same_seed_same_result_other_seed_differs() -> None:
    cfg = Config()
    a = build_closed_loop(cfg, scenarios=("setpoint1",))
    b = build_closed_loop(cfg, scenarios=("setpoint1",))
    c = build_closed_loop(
        replace(cfg, simulation=replace(cfg.simulation, seed=7)), scenarios=("setpoint1",)
    )
    ta, tb, tc = (lp.simulate(lp.default_gains)[0] for lp in (a, b, c))
    assert np.array_equal(ta.traces["delta"], tb.traces["delta"])
    assert not np.array_equal(ta.traces["delta"], tc.traces["delta"])


def test_noise_of_a_scenario_does_not_depend_on_the_others() -> None:
    one = build_closed_loop(Config(), scenarios=("setpoint3",))
    all_ = build_closed_loop(Config())
    assert np.array_equal(one.signals[0].noise, all_.signals[2].noise)


def test_user_scenarios_and_prefilter() -> None:
    custom = (
        Scenario(
            name="stairs",
            kind="staircase",
            duration=40.0,
            levels_deg=(20.0, -20.0),
            switch_times=(0.0, 20.0),
        ),
        Scenario(name="wave", kind="sine", duration=40.0, amplitude_deg=10.0, period=40.0),
    )
    sim = SimulationSettings(
        scenarios=("stairs", "wave"), custom=custom, prefilter=Prefilter(enabled=True, omega=0.5)
    )
    loop = build_closed_loop(Config(simulation=sim))
    trajs = loop.simulate(loop.default_gains)
    stairs, wave = loop.metrics(trajs)
    assert trajs[0].signals.command_deg == -20.0
    assert abs(stairs["final_error_deg"][0]) < 2.0
    assert wave["rmse_deg"][0] < 2.0
    ref = trajs[0].signals.ref
    assert ref[0, 0] == 0.0 and np.abs(np.diff(ref[0])).max() < math.radians(0.5)
