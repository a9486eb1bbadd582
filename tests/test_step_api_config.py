"""HeadingController.from_config / .from_run: exactly the controller simulate runs.

Driven around the toolbox's own plant (RK4 at the simulation step, the controller
every ``hold`` steps on the noisy measurement, the reference from the
controller's own prefilter) it reproduces ``toolbox.simulate`` for every law and
discretisation, with and without the servo's rate limit; the fin is one model
(the servo's rate limit is the plant's, not a limit on the command).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import toolbox
from toolbox.config import Config
from toolbox.control.settings import FoSMCGains, SoSMCGains
from toolbox.plant.actuator import Actuator
from toolbox.plant.model import rk4_step
from toolbox.sim.controller import HeadingController
from toolbox.sim.run import SimulationResult, simulate
from toolbox.sim.scenarios import Prefilter, Scenario, command

#: A short 20 deg turn: the transient, the approach and some holding.
TURN = Scenario("turn", duration=8.0, command_deg=20.0)
#: (law, sosmc discretisation, fosmc switching)
LAWS = [
    ("sosmc", "explicit", "sat"),
    ("sosmc", "implicit", "sat"),
    ("fosmc", "explicit", "sign"),
    ("fosmc", "explicit", "sat"),
    ("fosmc", "explicit", "tanh"),
    ("pid", "explicit", "sat"),
]


def config(discretisation: str, switching: str, rate: float, prefilter: bool, hz: float) -> Config:
    """The profile's plant with a servo rate limit ``rate`` deg/s and the :data:`TURN`."""
    cfg = toolbox.load_profile("engineering")
    ctl = replace(
        cfg.controller,
        rate_hz=hz,
        sosmc=SoSMCGains(discretisation=discretisation),
        fosmc=FoSMCGains(switching=switching),
    )
    sim = replace(cfg.simulation, prefilter=Prefilter(enabled=prefilter), custom=(TURN,))
    plant = replace(cfg.plant, rudder_rate_max_deg_s=rate)
    return replace(cfg, controller=ctl, simulation=sim, plant=plant)


def run_loop(ctrl: HeadingController, res: SimulationResult) -> dict[str, np.ndarray]:
    """The user's loop around the toolbox's plant: what simulate does, one call at a time."""
    loop = res.loop
    sig, model = loop.signals[0], loop.model
    raw_cmd = command(TURN, sig.t)
    x = np.zeros((1, 4))
    out = {n: np.empty(sig.n_steps) for n in ("psi", "delta", "delta_c", "delta_c_sat")}
    for k in range(sig.n_steps):
        if k % sig.hold == 0:
            nz = sig.noise[k // sig.hold]
            ref = ctrl.reference(raw_cmd[k])
            meas = (x[0, 2] + nz[0], x[0, 1] + nz[1], x[0, 0] / model.speed + nz[2])
            delta = ctrl.step(*meas, *ref, speed=model.speed, t=k * sig.dt)
        out["psi"][k], out["delta"][k] = x[0, 2], x[0, 3]
        out["delta_c"][k], out["delta_c_sat"][k] = ctrl.command.raw, delta
        x = rk4_step(model, x, np.array([delta]), *sig.dist[:, k], sig.dt)
    return out


@pytest.mark.parametrize("rate", [20.0, math.inf], ids=["servo-rate-limit", "no-rate-limit"])
@pytest.mark.parametrize(("kind", "discretisation", "switching"), LAWS)
def test_from_config_reproduces_simulate(
    kind: str, discretisation: str, switching: str, rate: float
) -> None:
    cfg = config(discretisation, switching, rate, prefilter=False, hz=100.0)
    res = simulate(cfg, kind, scenarios="turn")
    ctrl = HeadingController.from_config(res.loop.config)
    mine = run_loop(ctrl, res)
    traces = res.trajectories[0].traces
    assert np.ptp(traces["delta_c_sat"][0]) > 0.1, "the run exercises the law"
    # numpy's tanh and the C library's (the step API's) differ by an ulp now and then
    atol = 1e-9 if switching == "tanh" and kind == "fosmc" else 0.0
    for name, trace in mine.items():
        np.testing.assert_allclose(trace, traces[name][0], rtol=0, atol=atol, err_msg=name)


@pytest.mark.parametrize("hz", [100.0, 50.0])
def test_from_config_with_the_prefilter_reproduces_simulate(hz: float) -> None:
    cfg = config("implicit", "sat", 20.0, prefilter=True, hz=hz)
    res = simulate(cfg, scenarios="turn")
    ctrl = HeadingController.from_config(res.loop.config)
    assert ctrl.reference_model is not None and ctrl.reference_model.dt == 1.0 / hz
    mine = run_loop(ctrl, res)
    traces = res.trajectories[0].traces
    # at 50 Hz the prefilter steps once per controller period instead of twice: the
    # same exact discretisation of a held command, to rounding
    atol = 0.0 if hz == 100.0 else 1e-9
    for name, trace in mine.items():
        np.testing.assert_allclose(trace, traces[name][0], rtol=0, atol=atol, err_msg=name)


@pytest.mark.parametrize(
    ("kind", "gains"),
    # docs/design.md's engineering designs (its PID's ki = 4.5e-7 is below the gain
    # range every front door accepts, 1e-6: here 0, a PD)
    [("pid", [4.078, 0.0, 9.999]), ("fosmc", [0.249, 0.5796, 0.03754])],
)
def test_the_servo_rate_limit_is_not_a_command_rate_limit(kind: str, gains: list[float]) -> None:
    """The engineering designs overshoot the 10 deg step by 2-4 % (simulate); the
    same 20 deg/s applied to the 100 Hz command as well is another actuator."""
    cfg = toolbox.load_profile("engineering")
    res = simulate(cfg, kind, gains, "setpoint1")
    ctrl = HeadingController.from_config(res.loop.config)
    assert ctrl.actuator is not None and not ctrl.actuator.command_rate_limited
    assert math.isclose(ctrl.actuator.rate_max, math.radians(20.0))
    wrong = replace(ctrl.actuator, command_rate_max=ctrl.actuator.rate_max)
    overshoot = {}
    for name, act in (("right", ctrl.actuator), ("wrong", wrong)):
        c = HeadingController(ctrl.law, gains, act, nominal_speed=ctrl.nominal_speed)
        psi = _step_response(c, res)
        overshoot[name] = 100.0 * (math.degrees(psi.max()) - 10.0) / 10.0
    assert overshoot["right"] == pytest.approx(res.rows[0]["overshoot_pct"], abs=1e-9)
    assert overshoot["right"] < 5.0 < 50.0 < overshoot["wrong"]


def _step_response(ctrl: HeadingController, res: SimulationResult) -> np.ndarray:
    loop = res.loop
    sig, model = loop.signals[0], loop.model
    x, psi = np.zeros((1, 4)), np.empty(sig.n_steps)
    for k in range(sig.n_steps):
        nz = sig.noise[k]
        meas = (x[0, 2] + nz[0], x[0, 1] + nz[1], x[0, 0] / model.speed + nz[2])
        d = ctrl.step(*meas, *sig.ref[:, k])
        psi[k] = x[0, 2]
        x = rk4_step(model, x, np.array([d]), *sig.dist[:, k], sig.dt)
    return psi


def test_the_fin_model_is_the_plants_servo() -> None:
    cfg = toolbox.load_profile("engineering")
    act = Actuator.from_plant(cfg.plant)
    model = toolbox.SwayYawModel.from_settings(cfg.plant)
    rng = np.random.default_rng(1)
    delta, cmd = rng.uniform(-0.4, 0.4, 500), rng.uniform(-0.6, 0.6, 500)
    x = np.stack([np.zeros(500), np.zeros(500), np.zeros(500), delta], axis=1)
    plant_rate = model.derivatives(x, cmd, 0.0)[:, 3]
    np.testing.assert_array_equal(act.servo_rate(delta, cmd), plant_rate)
    # the exact held-command step of the servo against fine RK4 of the plant's servo
    for d0, c in zip(delta[:10], cmd[:10], strict=True):
        fine = np.array([[0.0, 0.0, 0.0, d0]])
        for _ in range(200):
            fine = rk4_step(model, fine, np.array([c]), 0.0, 0.0, 0.0, 1e-4)
        assert act.servo_step(d0, c, 0.02) == pytest.approx(fine[0, 3], abs=1e-9)
