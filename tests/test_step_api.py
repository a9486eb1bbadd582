"""The step API: HeadingController and ReferenceModel inside a foreign loop.

Driven around the toolbox's own plant they reproduce ``toolbox.sim`` for every law
and discretisation; they refuse another sample period, a batch of gains and a bad
state; the actuator's limits hold; a state snapshot branches a run exactly.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolbox.config import Config
from toolbox.control.nominal import nominal_model
from toolbox.control.settings import SoSMCGains
from toolbox.errors import ConfigError
from toolbox.plant.actuator import Actuator
from toolbox.plant.model import SwayYawModel, rk4_step
from toolbox.sim.closed_loop import simulate
from toolbox.sim.controller import ControllerState, HeadingController
from toolbox.sim.reference_model import ReferenceModel
from toolbox.sim.scenarios import Prefilter, Scenario, command, reference
from toolbox.sim.setup import ClosedLoop, build_closed_loop
from toolbox.sim.signals import ScenarioSignals, SensorSettings

QUIET = SensorSettings(0.0, 0.0, 0.0)
#: A 30 deg turn, long enough for the transient and the approach of the set point.
TURN = Scenario("turn", duration=10.0, command_deg=30.0)
#: (controller, sosmc discretisation, controller rate in Hz)
LAWS = [
    ("sosmc", "explicit", 100.0),
    ("sosmc", "implicit", 100.0),
    ("fosmc", "explicit", 100.0),
    ("pid", "explicit", 100.0),
    ("sosmc", "explicit", 50.0),
]


def quiet_loop(kind: str, discretisation: str, rate_hz: float, prefilter: bool) -> ClosedLoop:
    """The default plant and the :data:`TURN` scenario, without sensor noise."""
    cfg = Config(sensors=QUIET)
    ctrl = replace(cfg.controller, rate_hz=rate_hz, sosmc=SoSMCGains(discretisation=discretisation))
    sim = replace(cfg.simulation, prefilter=Prefilter(enabled=prefilter), custom=(TURN,))
    return build_closed_loop(replace(cfg, controller=ctrl, simulation=sim), kind, ("turn",))


def foreign_loop(
    ctrl: HeadingController,
    model: SwayYawModel,
    sig: ScenarioSignals,
    refs: ReferenceModel | None = None,
) -> dict[str, np.ndarray]:
    """A user's loop: RK4 on the toolbox's plant, the controller every ``hold`` steps.

    With ``refs`` the reference comes from the step-by-step model fed the raw command.
    """
    x = np.zeros((1, 4))
    raw = command(TURN, sig.t)
    out = {n: np.empty(sig.n_steps) for n in ("psi", "r", "delta", "delta_c", "x", "nu")}
    for k in range(sig.n_steps):
        ref = sig.ref[:, k] if refs is None else refs.step(raw[k])
        if k % sig.hold == 0:
            U = model.speed
            delta_c = ctrl.step(x[0, 2], x[0, 1], x[0, 0] / U, *ref, t=k * sig.dt)
        out["psi"][k], out["r"][k], out["delta"][k] = x[0, 2], x[0, 1], x[0, 3]
        out["delta_c"][k], out["x"][k], out["nu"][k] = delta_c, ctrl.last["x"], ctrl.last["nu"]
        x = rk4_step(model, x, np.array([delta_c]), *sig.dist[:, k], sig.dt)
    return out


@pytest.mark.parametrize(("kind", "discretisation", "rate_hz"), LAWS)
def test_the_step_api_reproduces_the_simulator(
    kind: str, discretisation: str, rate_hz: float
) -> None:
    assert_step_api_reproduces(quiet_loop(kind, discretisation, rate_hz, prefilter=False))


#: Speed-scheduled laws with feed-forward (``[controller.<law>]`` keys), off the design speed.
SCHEDULED = [
    ("pid", {"schedule": "speed", "feedforward": "model"}),
    ("pid", {"schedule": "speed", "feedforward": "reference"}),
    ("pid", {"schedule": "none", "feedforward": "model"}),
    ("fosmc", {"schedule": "speed"}),
]


@pytest.mark.parametrize(("kind", "options"), SCHEDULED)
def test_the_step_api_reproduces_the_simulator_for_scheduled_laws(
    kind: str, options: dict[str, str]
) -> None:
    base = quiet_loop(kind, "explicit", 100.0, prefilter=True).config
    ctrl = replace(base.controller, **{kind: replace(getattr(base.controller, kind), **options)})
    # A brisk prefilter: psi_d_ddot, which the feed-forward reads, is far from zero.
    sim = replace(base.simulation, prefilter=Prefilter(enabled=True, omega=1.5))
    cfg = replace(base, controller=ctrl, plant=replace(base.plant, speed=1.8), simulation=sim)
    loop = build_closed_loop(cfg, kind, ("turn",))
    assert loop.law.schedule == options["schedule"]
    assert_step_api_reproduces(loop)


def assert_step_api_reproduces(loop: ClosedLoop) -> None:
    """A foreign loop around :class:`HeadingController` gives the simulator's traces."""
    sig = loop.signals[0]
    gains = loop.default_gains * 1.2
    batch = simulate(loop.model, loop.law, gains[None, :], sig)
    mine = foreign_loop(HeadingController(loop.law, gains), loop.model, sig)
    assert np.ptp(batch.traces["delta_c"][0]) > 0.1, "the run exercises the law"
    for name, trace in mine.items():
        np.testing.assert_allclose(trace, batch.traces[name][0], rtol=0, atol=1e-12, err_msg=name)


def test_the_reference_model_is_the_simulators_prefilter() -> None:
    staircase = Scenario("s", "staircase", 40.0, levels_deg=(20.0, -35.0), switch_times=(1.0, 15.0))
    pre, dt = Prefilter(enabled=True, omega=0.7, zeta=0.9), 0.01
    t = np.arange(4000) * dt
    expected = np.stack(reference(staircase, t, pre, dt))
    refs = ReferenceModel.from_prefilter(pre, dt)
    got = np.array([refs.step(u) for u in command(staircase, t)]).T
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)
    assert np.abs(expected[2]).max() > 0.01, "the filter moved"


def test_a_loop_on_the_reference_model_reproduces_the_prefiltered_simulation() -> None:
    loop = quiet_loop("sosmc", "explicit", 50.0, prefilter=True)
    sig = loop.signals[0]
    batch = simulate(loop.model, loop.law, loop.default_gains[None, :], sig)
    refs = ReferenceModel.from_prefilter(loop.config.simulation.prefilter, sig.dt)
    mine = foreign_loop(HeadingController(loop.law, loop.default_gains), loop.model, sig, refs)
    for name, trace in mine.items():
        np.testing.assert_allclose(trace, batch.traces[name][0], rtol=0, atol=1e-12, err_msg=name)


@pytest.fixture(scope="module")
def loop() -> ClosedLoop:
    return quiet_loop("sosmc", "explicit", 100.0, prefilter=False)


def test_another_period_is_refused_in_one_line(loop: ClosedLoop) -> None:
    ctrl = HeadingController(loop.law, loop.default_gains)
    ctrl.step(0.0, 0.0, 0.0, 0.1, dt=0.01)
    with pytest.raises(ConfigError, match=r"^step: dt = 0.02 s, but this runs at dt = 0.01 s$"):
        ctrl.step(0.0, 0.0, 0.0, 0.1, dt=0.02)
    ctrl.step(0.0, 0.0, 0.0, 0.1, t=5.0)
    ctrl.step(0.0, 0.0, 0.0, 0.1, t=5.01)
    ctrl.step(0.0, 0.0, 0.0, 0.1)  # the clock advances to 5.02 s
    with pytest.raises(ConfigError, match=r"t = 5.04 s is .* after the last sample"):
        ctrl.step(0.0, 0.0, 0.0, 0.1, t=5.04)
    ctrl.step(0.0, 0.0, 0.0, 0.1, t=5.03)
    refs = ReferenceModel(dt=0.01)
    with pytest.raises(ConfigError, match=r"ReferenceModel\.step: dt = 0\.1 s"):
        refs.step(1.0, dt=0.1)


def test_a_batch_of_gains_is_refused_not_cut_to_its_first_row(loop: ClosedLoop) -> None:
    g = loop.default_gains
    with pytest.raises(ConfigError, match="one set of sosmc gains, got a batch of 2 rows"):
        HeadingController(loop.law, np.vstack([g, 2 * g]))
    with pytest.raises(ConfigError, match="sosmc takes 4 gains"):
        HeadingController(loop.law, g[:3])
    by_name = HeadingController(loop.law, {"lam": 0.5, "mu1": 0.5, "mu2": 1.5, "wt": 1.0})
    assert by_name.gains == dict(zip(loop.law.gain_names, g.tolist(), strict=True))
    assert HeadingController(loop.law, g[None, :]).gains == by_name.gains


def test_a_bad_state_is_refused(loop: ClosedLoop) -> None:
    ctrl = HeadingController(loop.law, loop.default_gains)
    with pytest.raises(ConfigError, match="sosmc has 1 integrator"):
        ctrl.set_state(ControllerState((0.0, 0.0)))
    with pytest.raises(ConfigError, match=r"integrators\[0\] = 'nan'"):
        ctrl.set_state(ControllerState((math.nan,)))
    with pytest.raises(ConfigError, match="previous_command = inf"):
        ctrl.set_state(ControllerState((0.0,), math.inf))
    with pytest.raises(ConfigError, match="takes a ControllerState, got tuple"):
        ctrl.set_state((0.0,))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"ReferenceModel\.set_state takes 3 values"):
        ReferenceModel().set_state((0.0, 0.0))  # type: ignore[arg-type]


def test_the_command_side_limits_hold_and_both_commands_are_available(loop: ClosedLoop) -> None:
    sig = loop.signals[0]
    act = Actuator.from_degrees(10.0, command_rate_max_deg_s=20.0)
    ctrl = HeadingController(loop.law, loop.default_gains, act)
    x, raw, out = np.zeros((1, 4)), [], []
    for k in range(sig.n_steps):
        delta = ctrl.step(x[0, 2], x[0, 1], x[0, 0] / loop.model.speed, sig.ref[0, k])
        assert delta == ctrl.command.limited
        raw.append(ctrl.command.raw)
        out.append(delta)
        x = rk4_step(loop.model, x, np.array([delta]), *sig.dist[:, k], sig.dt)
    raw_a, out_a = np.array(raw), np.array(out)
    assert np.abs(raw_a).max() > act.delta_max, "the law asks for more than the rudder gives"
    assert np.abs(out_a).max() <= act.delta_max
    steps = np.diff(np.concatenate([[0.0], out_a]))
    assert np.abs(steps).max() <= act.command_rate_max * ctrl.dt * (1 + 1e-12)
    assert np.isclose(np.abs(steps).max(), act.command_rate_max * ctrl.dt), "the limit was active"
    assert abs(math.degrees(float(x[0, 2])) - 30.0) < 3.0, "still reaches the set point"


def test_position_limit_only_changes_nothing_on_the_toolbox_plant(loop: ClosedLoop) -> None:
    sig = loop.signals[0]
    batch = simulate(loop.model, loop.law, loop.default_gains[None, :], sig)
    limited = HeadingController(loop.law, loop.default_gains, Actuator(loop.model.delta_max))
    mine = foreign_loop(limited, loop.model, sig)
    np.testing.assert_array_equal(mine["psi"], batch.traces["psi"][0])


@pytest.mark.parametrize("kind", ["sosmc", "fosmc", "pid"])
def test_a_snapshot_branches_a_run_into_identical_continuations(kind: str) -> None:
    loop = quiet_loop(kind, "explicit", 100.0, prefilter=False)
    sig, model = loop.signals[0], loop.model
    act = Actuator.from_degrees(15.0, command_rate_max_deg_s=30.0)
    ctrl = HeadingController(loop.law, loop.default_gains, act)

    def run(x: np.ndarray, ks: range) -> list[float]:
        out = []
        for k in ks:
            out.append(
                ctrl.step(x[0, 2], x[0, 1], x[0, 0] / model.speed, sig.ref[0, k], t=k * sig.dt)
            )
            x = rk4_step(model, x, np.array([out[-1]]), *sig.dist[:, k], sig.dt)
        return out

    x = np.zeros((1, 4))
    for k in range(200):
        d = ctrl.step(x[0, 2], x[0, 1], x[0, 0] / model.speed, sig.ref[0, k], t=k * sig.dt)
        x = rk4_step(model, x, np.array([d]), *sig.dist[:, k], sig.dt)
    snapshot = ctrl.get_state()
    assert len(snapshot.integrators) == loop.law.n_states and snapshot.time == 199 * sig.dt
    first = run(x.copy(), range(200, 500))
    ctrl.reset()
    ctrl.set_state(snapshot)
    assert run(x.copy(), range(200, 500)) == first
    with pytest.raises(AttributeError):
        snapshot.previous_command = 0.0  # type: ignore[misc]


def test_from_nominal_builds_the_simulators_law(loop: ClosedLoop) -> None:
    pf, model = loop.model.paper_form, loop.model
    ctrl = HeadingController.from_nominal(
        "sosmc", loop.default_gains, dt=0.01, delta_max=model.delta_max,
        C1=pf.C1, C2=pf.C2, C3=pf.C3,
    )  # fmt: skip
    assert ctrl.law == loop.law
    pid = HeadingController.from_nominal("pid", [1.5, 0.3, 2.0], dt=0.1, actuator=Actuator(0.2))
    assert pid.law.delta_max == 0.2 and pid.dt == 0.1
    with pytest.raises(ConfigError, match=r"pid has no nominal model \(drop C3\)"):
        HeadingController.from_nominal("pid", [1.5, 0.3, 2.0], dt=0.1, delta_max=0.2, C3=1.0)
    with pytest.raises(ConfigError, match="give delta_max"):
        HeadingController.from_nominal("fosmc", [0.5, 0.3, 0.05], dt=0.1, K=1.0, T=2.0)
    with pytest.raises(ConfigError, match="either C1, C2, C3 or Nomoto K, T"):
        nominal_model(1.0, 0.0, 1.0, K=1.0, T=2.0)
    with pytest.raises(ConfigError, match=r"C3h = -0\.5 must be > 0"):
        nominal_model(K=1.0, T=-2.0)


def test_a_nominal_model_measured_at_one_speed_scales_to_another() -> None:
    slow, fast = (SwayYawModel.from_settings(replace(Config().plant, speed=u)) for u in (1.5, 2.0))
    p, q = slow.paper_form, fast.paper_form
    scaled = nominal_model(p.C1, p.C2, p.C3, measured_at=1.5, speed=2.0)
    np.testing.assert_allclose((scaled.C1h, scaled.C2h, scaled.C3h), (q.C1, q.C2, q.C3), rtol=1e-12)
    nomoto = nominal_model(K=-1.1, T=-1.2, measured_at=1.0, speed=2.0)
    np.testing.assert_allclose((nomoto.C1h, nomoto.C2h, nomoto.C3h), (2 / 1.2, 0.0, 4 * 1.1 / 1.2))
    with pytest.raises(ConfigError, match="both measured_at and speed"):
        nominal_model(1.0, 0.0, 1.0, speed=2.0)


def test_the_worked_example_of_the_docs_runs_and_turns_the_vehicle(
    capsys: pytest.CaptureFixture[str],
) -> None:
    text = (Path(__file__).resolve().parents[1] / "docs" / "step_api.md").read_text()
    design, example, branch = re.findall(r"```python\n(.*?)```", text, re.S)[:3]
    first: dict[str, object] = {}
    exec(compile(design, "step_api.md", "exec"), first)
    assert isinstance(first["ctrl"], HeadingController)
    ns: dict[str, object] = {}
    exec(compile(example, "step_api.md", "exec"), ns)
    printed = capsys.readouterr().out
    assert printed in text, "the documented output is what the example prints"
    ctrl, x = ns["ctrl"], ns["x"]
    assert isinstance(ctrl, HeadingController) and isinstance(x, np.ndarray)
    assert abs(math.degrees(x[1]) - 30.0) < 0.1
    exec(compile(branch, "step_api.md", "exec"), ns)
    assert ctrl.get_state() == ns["state"]


def test_speed_parts_are_two_finite_numbers_with_a_nominal_speed() -> None:
    """``speed_parts`` (a vehicle's speed-independent damping): refused in one line when
    not two finite numbers or without a ``nominal_speed``; both 0 is the plain scaling."""
    from toolbox.profiles import load_profile

    ctrl = HeadingController.from_config(load_profile("engineering"))
    args = (ctrl.law, ctrl.gains, ctrl.actuator)
    for bad in ((1.0,), (1.0, math.nan), ("a", 1.0), 3.0):
        with pytest.raises(ConfigError, match=r"speed_parts"):
            HeadingController(*args, nominal_speed=1.5, speed_parts=bad)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"speed_parts need a nominal_speed"):
        HeadingController(*args, speed_parts=(0.1, 0.2))
    plain = HeadingController(*args, nominal_speed=1.5, speed_parts=(0.0, 0.0))
    assert plain.speed_parts is None and ctrl.speed_parts is None, "built-in sets: none"
    parted = HeadingController(*args, nominal_speed=1.5, speed_parts=(-0.2, -3.0))
    for c in (plain, parted):
        c.step(0.1, 0.05, 0.01, 0.0, speed=1.5)
    assert parted.command.raw == plain.command.raw, "at U0 the parts change nothing"
    plain.step(0.1, 0.05, 0.01, 0.0, speed=1.0)
    parted.step(0.1, 0.05, 0.01, 0.0, speed=1.0)
    assert parted.command.raw != plain.command.raw, "elsewhere they do"
