"""Bad input at the step API's front door, and bad measurements at run time.

Two kinds of bad, two behaviours (``docs/step_api.md``, "Bad input"):

* a wrong *type*, shape or setting (a string for a heading, three numbers for
  one sample, an unknown discretisation, gains out of range, a float for an
  actuator) is a programming error: ``ConfigError`` with one line naming the
  culprit, and nothing is created or changed;
* a *value* that is a number but not a usable measurement (NaN, inf, out of
  range) happens on a vehicle: the sample is held (the previous command, the
  law's state untouched), ``fault`` names the input, the output is never NaN and
  later samples are exactly those of a controller that never saw it.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import toolbox
from toolbox.errors import ConfigError
from toolbox.sim.controller import HeadingController
from toolbox.sim.reference_model import ReferenceModel

NOMINAL = {"C1": -0.5, "C2": -6.8, "C3": 1.6}
SOSMC = [0.5, 0.5, 1.5, 1.0]


def sosmc(**kw: Any) -> HeadingController:
    """A super-twisting controller from a nominal model (``kw`` overrides)."""
    args: dict[str, Any] = {"dt": 0.01, "delta_max": 0.26, "speed": 1.5, "measured_at": 1.5}
    args.update(NOMINAL)
    args.update(kw)
    gains = args.pop("gains", SOSMC)
    return HeadingController.from_nominal("sosmc", gains, **args)


@pytest.fixture(scope="module")
def engineering() -> toolbox.Config:
    return toolbox.load_profile("engineering")


@pytest.fixture
def ctrl() -> HeadingController:
    c = sosmc()
    c.step(0.1, 0.0, 0.0, 0.3, t=0.0)  # some state to keep
    return c


#: (culprit named in the message, call building something)
CONSTRUCTION: list[tuple[str, Callable[[], Any]]] = [
    ("discretisation", lambda: sosmc(discretisation="bogus")),
    ("discretisation", lambda: sosmc(discretisation="IMPLICIT")),
    ("switching", lambda: sosmc(switching="SAT")),
    ("use_beta", lambda: sosmc(use_beta="no")),
    ("anti_windup", lambda: sosmc(anti_windup=1)),
    ("lam", lambda: sosmc(gains=[1e300, 1.0, 1.0, 1.0])),
    ("mu1", lambda: sosmc(gains=[0.5, 1e-9, 1.0, 1.0])),
    ("wt", lambda: sosmc(gains={"lam": 0.5, "mu1": 0.5, "mu2": 1.5, "wt": 2e6})),
    ("gains", lambda: sosmc(gains=["a", "b", "c", "d"])),
    ("gains", lambda: sosmc(gains={"lam": "x", "mu1": 0.5, "mu2": 1.5, "wt": 1.0})),
    ("gains", lambda: sosmc(gains=None)),
    ("lam", lambda: sosmc(gains=[math.nan, 1.0, 1.0, 1.0])),
    ("4 gains", lambda: sosmc(gains=[0.5, 0.5, 1.5])),
    ("actuator", lambda: sosmc(actuator=0.26)),
    ("dt", lambda: sosmc(dt="0.01")),
    ("delta_max", lambda: sosmc(delta_max=-0.2)),
    ("kind", lambda: HeadingController.from_nominal("lqr", SOSMC, dt=0.01, delta_max=0.2)),
    ("actuator", lambda: HeadingController(sosmc().law, SOSMC, actuator=0.26)),
    ("lam", lambda: HeadingController(sosmc().law, [1e300, 1.0, 1.0, 1.0])),
    ("law", lambda: HeadingController("sosmc", SOSMC)),  # type: ignore[arg-type]
    ("reference", lambda: HeadingController(sosmc().law, SOSMC, reference="prefilter")),
    ("nominal_speed", lambda: HeadingController(sosmc().law, SOSMC, nominal_speed=-1.0)),
    ("nominal_speed", lambda: HeadingController(sosmc().law, SOSMC, nominal_speed="1.5")),
    ("delta_max", lambda: toolbox.Actuator("0.26")),
    ("time_constant", lambda: toolbox.Actuator(0.26, time_constant=0.0)),
    ("command_rate_max", lambda: toolbox.Actuator(0.26, command_rate_max=-1.0)),
    ("rate_max_deg_s", lambda: toolbox.Actuator.from_degrees(15.0, "20")),
    ("dt", lambda: ReferenceModel(dt="0.01")),
    ("psi0", lambda: ReferenceModel(psi0=math.nan)),
    ("cfg", lambda: HeadingController.from_config("engineering")),  # type: ignore[arg-type]
    ("cfg", lambda: HeadingController.from_config({"plant": {}})),  # type: ignore[arg-type]
    ("controller", lambda: HeadingController.from_config(toolbox.Config(), controller="lqr")),
    ("kp", lambda: HeadingController.from_config(toolbox.Config(), [1e300, 0, 0], "pid")),
    ("nowhere", lambda: HeadingController.from_run("nowhere", logs="no-such-logs")),
    # an option is a string of its own law: not an array, not another law's option
    ("discretisation", lambda: sosmc(discretisation=np.array(["implicit"]))),
    ("discretisation", lambda: sosmc(discretisation=np.array(["explicit", "implicit"]))),
    ("discretisation = 'implicit' is an option of sosmc, not of fosmc",
     lambda: HeadingController.from_nominal("fosmc", [0.5, 0.3, 0.05], dt=0.01, delta_max=0.26,
                                            **NOMINAL, discretisation="implicit")),
    ("switching = 'tanh' is an option of fosmc, not of sosmc", lambda: sosmc(switching="tanh")),
    # parts that must agree with the law
    ("reference runs at dt = 0.02 s, the law at dt = 0.01 s",
     lambda: HeadingController(sosmc().law, SOSMC, reference=ReferenceModel(dt=0.02))),
    ("previous_command = 5.0 rad is beyond the law's rudder limit",
     lambda: sosmc().set_state(toolbox.ControllerState((0.0,), 5.0, None))),
    ("psi0 = 10000000.0", lambda: ReferenceModel(psi0=1e7)),
    ("nominal model: K = 'nan'",
     lambda: HeadingController.from_nominal("sosmc", SOSMC, dt=0.01, delta_max=0.26,
                                            K=math.nan, T=1.0)),
    ("delta_c", lambda: toolbox.Actuator(0.26).servo_step(0.0, math.nan, 0.01)),
    ("delta", lambda: toolbox.Actuator(0.26).servo_step(math.inf, 0.0, 0.01)),
]  # fmt: skip


def _one_line_error(call: Callable[[], Any], culprit: str) -> str:
    with pytest.raises(ConfigError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message and message, message
    assert culprit in message, message
    return message


@pytest.mark.parametrize(("culprit", "call"), CONSTRUCTION, ids=[c for c, _ in CONSTRUCTION])
def test_a_bad_argument_is_one_line_naming_it_and_nothing_is_created(
    culprit: str, call: Callable[[], Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    _one_line_error(call, culprit)
    assert os.listdir(tmp_path) == []


#: (culprit, keyword arguments of one step call on top of a good sample)
STEPS: list[tuple[str, dict[str, Any]]] = [
    ("dt", {"dt": "0.01"}),
    ("dt", {"dt": 0.02}),
    ("psi", {"psi": "a"}),
    ("psi", {"psi": np.zeros(3)}),
    ("psi", {"psi": None}),
    ("r", {"r": [0.0]}),
    ("beta", {"beta": True}),
    ("psi_d", {"psi_d": 1j}),
    ("psi_d_ddot", {"psi_d_ddot": "0"}),
    ("speed", {"speed": "1.5"}),
    ("t", {"t": "1.0"}),
    ("t", {"t": 5.0}),
]


@pytest.mark.parametrize(
    ("culprit", "kw"), STEPS, ids=[f"{c}-{i}" for i, (c, _) in enumerate(STEPS)]
)
def test_a_bad_step_call_is_refused_and_changes_nothing(
    ctrl: HeadingController, culprit: str, kw: dict[str, Any]
) -> None:
    before, command = ctrl.get_state(), ctrl.command
    sample: dict[str, Any] = {"psi": 0.1, "r": 0.0, "beta": 0.0, "psi_d": 0.3, "t": 0.01}
    _one_line_error(lambda: ctrl.step(**{**sample, **kw}), culprit)
    assert ctrl.get_state() == before and ctrl.command == command


def test_speed_for_a_controller_without_a_nominal_speed_is_refused() -> None:
    plain = HeadingController(sosmc().law, SOSMC)
    _one_line_error(lambda: plain.step(0.0, 0.0, 0.0, 0.1, speed=1.5), "nominal_speed")
    _one_line_error(lambda: ReferenceModel().step("north"), "psi_cmd")
    _one_line_error(lambda: plain.reference([0.1, 0.2]), "psi_cmd")


BAD_VALUES = [math.nan, math.inf, -math.inf]
#: (input, a finite value outside its range)
OUT_OF_RANGE = [
    ("psi", 1e7),
    ("r", 25.0),
    ("beta", 2.0),
    ("psi_d", -1e7),
    ("psi_d_dot", 21.0),
    ("psi_d_ddot", 2e3),
    ("speed", 0.0),
    ("speed", 11.0),
]
INPUTS = ("psi", "r", "beta", "psi_d", "psi_d_dot", "psi_d_ddot", "speed")
GOOD = {"psi": 0.05, "r": 0.01, "beta": 0.002, "psi_d": 0.3, "psi_d_dot": 0.0, "psi_d_ddot": 0.0}


def _sequence(n: int, seed: int) -> list[dict[str, float]]:
    rng = np.random.default_rng(seed)
    return [
        {**GOOD, "psi": float(v), "r": float(w), "speed": float(s)}
        for v, w, s in zip(
            rng.normal(0, 0.2, n), rng.normal(0, 0.05, n), rng.uniform(1, 2, n), strict=True
        )
    ]


@pytest.mark.parametrize(
    ("name", "value"),
    [(n, v) for n in INPUTS for v in BAD_VALUES] + OUT_OF_RANGE,
)
def test_a_bad_measurement_holds_the_last_command_and_never_poisons_the_next(
    engineering: toolbox.Config, name: str, value: float
) -> None:
    ctrl, twin = (HeadingController.from_config(engineering) for _ in range(2))
    samples, held = _sequence(60, 0), math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning either
        for k, sample in enumerate(samples):
            expected = twin.step(**sample) if k != 30 else None
            got = ctrl.step(**({**sample, name: value} if k == 30 else sample))
            assert math.isfinite(got)
            if k == 30:
                assert ctrl.fault == (name,) and ctrl.command.held and ctrl.faults == 1
                assert got == ctrl.command.limited == held
                assert ctrl.command.raw == twin.command.raw  # the last good sample's
                assert ctrl.get_state().integrators == twin.get_state().integrators
            else:
                assert got == expected and not ctrl.command.held and ctrl.fault == ()
                held = got
    assert ctrl.faults == 1 and twin.faults == 0


def test_an_input_the_law_does_not_read_cannot_make_a_sample_bad() -> None:
    pid = HeadingController.from_config(toolbox.Config(), controller="pid")  # the plain PID
    assert pid.reads == (True, True, False, True, True, False, False)
    pid.step(0.1, 0.0, math.nan, 0.3, 0.0, math.inf, speed=math.nan)
    assert pid.fault == () and not pid.command.held
    no_beta = sosmc(use_beta=False)
    assert not no_beta.reads[2]
    assert math.isfinite(no_beta.step(0.1, 0.0, math.nan, 0.3))
    assert no_beta.fault == ()


def test_a_bad_heading_command_does_not_poison_the_reference_model() -> None:
    """A bad command is the last good one: the outputs are those of a model that was
    given the last good command instead, from the bad sample on."""
    refs, twin = ReferenceModel(dt=0.1), ReferenceModel(dt=0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k in range(300):
            cmd = 0.5 if k < 20 else 1.0
            bad = {25: math.nan, 26: math.inf, 40: -1e9}.get(k)
            out = refs.step(cmd if bad is None else bad)
            assert refs.fault == (bad is not None)
            assert out == twin.step(cmd) and all(math.isfinite(v) for v in out)
    assert abs(refs.get_state().psi_d - 1.0) < 0.05, "still turning to the good command"
    ctrl = sosmc()
    assert ctrl.reference(math.nan) == (0.0, 0.0, 0.0) and ctrl.fault == ("psi_cmd",)
    assert ctrl.reference(0.4) == (0.4, 0.0, 0.0) and ctrl.fault == ()
    assert ctrl.reference(math.inf) == (0.4, 0.0, 0.0) and ctrl.fault == ("psi_cmd",)


# --- the rest of the Python front door: the same promise as the command line ----------

CFG = toolbox.Config()
RNG = np.random.default_rng(0)


def _tell_strings() -> Any:
    run = toolbox.make_optimizer("sar").start([[0.0, 1.0]], 100, RNG)
    return run.tell(["a"] * len(run.ask()))


def _identification() -> Any:
    import toolbox.identification.compare
    import toolbox.identification.identify
    import toolbox.identification.vehicle

    return toolbox.identification


def _remus() -> Any:
    from toolbox.plant.coefficients import load_coefficients

    return load_coefficients("remus100")


def _design() -> Any:
    from toolbox.sim.design import Design

    return Design.from_config(CFG)


def _file(tmp: Path, name: str, text: str) -> str:
    (tmp / name).write_text(text)
    return str(tmp / name)


#: (culprit named in the message, call); each raises before anything is made.
FRONT_DOOR: list[tuple[str, Callable[[], Any]]] = [
    # wrong types and shapes (family 2)
    ("gains", lambda: toolbox.simulate(gains="1,1,1,1")),
    ("gains", lambda: toolbox.simulate(gains=["a", "b", "c", "d"])),
    ("mu1", lambda: toolbox.simulate(gains={"lam": 1.0})),
    ("4 gains", lambda: toolbox.simulate(gains=[1.0, 1.0, 1.0])),
    ("batch of 2", lambda: toolbox.simulate(gains=[[1.0, 1.0, 1.0, 1.0]] * 2)),
    ("scenarios", lambda: toolbox.simulate(scenarios=["setpoint1", "setpoint1"])),
    ("scenarios", lambda: toolbox.simulate(scenarios=1)),
    ("nope", lambda: toolbox.simulate(scenarios=["nope"])),
    ("cfg", lambda: toolbox.simulate({})),
    ("cfg", lambda: toolbox.simulate("engineering")),  # type: ignore[arg-type]
    ("cfg", lambda: toolbox.simulate(0)),  # type: ignore[arg-type]
    ("seed", lambda: toolbox.simulate(seed="0")),  # type: ignore[arg-type]
    ("seed", lambda: toolbox.simulate(seed=2**70)),
    ("budget", lambda: toolbox.tune(CFG, budget="40")),  # type: ignore[arg-type]
    ("budget", lambda: toolbox.tune(CFG, budget=40.0)),  # type: ignore[arg-type]
    ("population", lambda: toolbox.tune(CFG, population="20")),  # type: ignore[arg-type]
    ("seed", lambda: toolbox.tune(CFG, seed=1.5)),  # type: ignore[arg-type]
    ("optimizer", lambda: toolbox.tune(CFG, optimizer=1)),  # type: ignore[arg-type]
    ("threads", lambda: toolbox.tune(CFG, budget=40, threads="2")),  # type: ignore[arg-type]
    ("callback", lambda: toolbox.tune(CFG, budget=40, callback=1)),  # type: ignore[arg-type]
    ("constraint", lambda: toolbox.tune(CFG, budget=40, constraint=1)),  # type: ignore[arg-type]
    ("objective", lambda: toolbox.tune(CFG, budget=40, objective=1)),  # type: ignore[arg-type]
    ("cfg", lambda: toolbox.tune({})),  # type: ignore[arg-type]
    ("cfg", lambda: toolbox.tune("paper")),  # type: ignore[arg-type]
    ("cfg", lambda: toolbox.linearise("x")),
    ("cfg", lambda: toolbox.build_closed_loop({})),  # type: ignore[arg-type]
    ("scenarios", lambda: toolbox.build_closed_loop(CFG, None, ("nope",))),
    ("gains", lambda: toolbox.check_conditions(gains="1,1,1,1")),
    ("cfg", lambda: toolbox.check_conditions({})),  # type: ignore[arg-type]
    ("box", lambda: toolbox.check_conditions(box="yes")),  # type: ignore[arg-type]
    ("envelope file", lambda: toolbox.check_conditions(envelope=1)),  # type: ignore[arg-type]
    ("plant", lambda: toolbox.Config(plant={})),  # type: ignore[arg-type]
    ("config file", lambda: toolbox.load_config(1)),  # type: ignore[arg-type]
    ("profile", lambda: toolbox.load_profile(1)),  # type: ignore[arg-type]
    ("Generator", lambda: toolbox.make_optimizer("sar").start([[0, 1]], 100, 0)),  # type: ignore[arg-type]
    ("fun", lambda: toolbox.make_optimizer("sar").minimize(None, [[0, 1]], 100, RNG)),  # type: ignore[arg-type]
    ("costs", _tell_strings),
    ("bounds[0]", lambda: toolbox.make_optimizer("sar").start([[-1e308, 1e308]], 100, RNG)),
    ("topic", lambda: toolbox.load_topic(".", 1)),  # type: ignore[arg-type]
    ("sources", lambda: toolbox.load_topic(1, "/auv/state")),  # type: ignore[arg-type]
    ("start", lambda: toolbox.load_topic(".", "/auv/state", start="a")),  # type: ignore[arg-type]
    ("errors", lambda: toolbox.runs_table(".", errors="x")),  # type: ignore[arg-type]
    ("zeta", lambda: toolbox.ReferenceModel(zeta="a")),  # type: ignore[arg-type]
    ("design", lambda: __import__("toolbox.export").export.export_design(None, "x")),  # type: ignore[arg-type]
    ("out", lambda: __import__("toolbox.export").export.export_design(_design(), 1)),  # type: ignore[arg-type]
    ("plant", lambda: toolbox.Actuator.from_plant({})),  # type: ignore[arg-type]
    ("dt", lambda: toolbox.Actuator(0.26).servo_step(0.0, 0.1, dt=-1.0)),
    ("logs", lambda: toolbox.simulate(scenarios="setpoint1").record(1)),  # type: ignore[arg-type]
    ("trials", lambda: __import__("toolbox.trials").trials.load_trials(1)),  # type: ignore[arg-type]
    ("trial", lambda: __import__("toolbox.trials").trials.load_trials([None])),  # type: ignore[list-item]
    ("trials", lambda: _identification().identify.identify("A01.csv")),
    ("settings", lambda: _identification().identify.identify([], {})),
    ("vehicle", lambda: _identification().compare.compare_model("v.toml", [])),
    ("vehicle file", lambda: _identification().vehicle.load_vehicle(1)),
    ("cfg", lambda: _identification().vehicle.apply_vehicle({}, "v.toml")),
    ("coefficients", lambda: toolbox.SwayYawModel("remus100")),  # type: ignore[arg-type]
    ("speed", lambda: toolbox.SwayYawModel(_remus(), speed=math.nan)),
    ("plant.speed", lambda: toolbox.SwayYawModel(_remus(), speed=-1.0)),
    ("rudder_max_deg", lambda: toolbox.SwayYawModel(_remus(), delta_max=1.0)),
    ("s", lambda: toolbox.SwayYawModel.from_settings({})),  # type: ignore[arg-type]
    ("Izz", lambda: replace(_remus(), Izz=-3.45)),
    ("m", lambda: replace(_remus(), m=math.inf)),
    ("positive definite", lambda: replace(_remus(), Yrdot=40.0, Nvdot=40.0)),
    ("Nuu_delta", lambda: replace(_remus(), Nuu_delta=0.0)),
    ("name", lambda: replace(_remus(), name="")),
    # gains and values outside their one range (family 4)
    ("lam", lambda: toolbox.simulate(gains=[1e300, 1.0, 1.0, 1.0])),
    ("lam", lambda: toolbox.simulate(gains=[1e-300, 1.0, 1.0, 1.0])),
    ("kd", lambda: toolbox.simulate(controller="pid", gains=[1.5, 0.3, 2e6])),
    ("lam", lambda: toolbox.check_conditions(gains=[1e300] * 4)),
    ("lam", lambda: toolbox.check_conditions(gains=[1e-300] * 4)),
    ("delta_max", lambda: toolbox.Actuator(math.radians(60.0))),
    ("dt", lambda: toolbox.ReferenceModel(dt=500.0)),
    ("nominal_speed", lambda: HeadingController(sosmc().law, SOSMC, nominal_speed=50.0)),
    ("measured_at", lambda: sosmc(measured_at=1e-9)),
    # requests that could not finish, and budgets below the first batch (families 3, 5)
    ("budget = 1", lambda: toolbox.tune(CFG, budget=1)),
    ("budget = 100000000000000000000", lambda: toolbox.tune(CFG, budget=10**20)),
    ("1000000000 candidate", lambda: toolbox.tune(CFG, population=10**9)),
    ("candidate(s)", lambda: toolbox.build_closed_loop(CFG).simulate(np.ones((10**6, 4)))),
    (
        "budget = 100000000000000000000",
        lambda: toolbox.make_optimizer("sar").start([[0, 1]], 10**20, RNG),
    ),
]


@pytest.mark.parametrize(("culprit", "call"), FRONT_DOOR, ids=[c for c, _ in FRONT_DOOR])
def test_the_python_front_door_refuses_in_one_line_and_makes_nothing(
    culprit: str, call: Callable[[], Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    _one_line_error(call, culprit)
    assert os.listdir(tmp_path) == []


#: (config file text, culprit): one range per quantity, read by load_config.
RANGES = [
    ("[tuning.pid]\nkp_bounds = [0.1, inf]\n", "tuning.pid.kp_bounds"),
    ("[tuning.pid]\nkp_bounds = [0.1, 1e300]\n", "tuning.pid.kp_bounds"),
    ("[tuning.pid]\nki_bounds = [0.0, 2e6]\n", "tuning.pid.ki_bounds"),
    ("[tuning]\nlam_bounds = [1e-9, 3.0]\n", "tuning.lam_bounds"),
    ("[controller.sosmc]\nlam = 1e300\n", "controller.sosmc"),
    ("[controller.fosmc]\nphi = 1e-9\n", "controller.fosmc"),
    ("[objective]\npenalty = inf\n", "objective.penalty"),
    ("[objective]\npenalty = 1e31\n", "objective.penalty"),
    ("[metrics]\nfinal_window = 1e9\n", "metrics.final_window"),
    ("[metrics]\nsteady_window = 3601.0\n", "metrics.steady_window"),
    ("[plant]\nspeed = 1e-4\n", "plant.speed"),
    ("[uncertainty]\nspeed_range = [0.0001, 2.0]\n", "uncertainty.speed_range"),
    ("[campaign.uncertainty]\nspeed_range = [1.0, 11.0]\n", "campaign.uncertainty.speed_range"),
    (
        "[campaign.uncertainty]\ndisturbance_scale = [0.0, 30.0]\n",
        "campaign.uncertainty.disturbance_scale",
    ),
    ('[campaign.uncertainty]\nrudder_factor = "all"\n', "campaign.uncertainty.rudder_factor"),
    ('[uncertainty]\nrudder_factor = "each"\n', "uncertainty.rudder_factor"),
    ("[campaign]\ncoef_spread = 0.3\n", "campaign.coef_spread"),
    ("[simulation]\nseed = 9223372036854775808\n", "simulation.seed"),
    ("[tuning]\nseed = -1\n", "tuning.seed"),
    ("[simulation.prefilter]\nzeta = nan\n", "zeta"),
]


@pytest.mark.parametrize(("text", "culprit"), RANGES, ids=[c for _, c in RANGES])
def test_a_config_outside_the_one_range_is_refused_naming_file_and_key(
    text: str, culprit: str, tmp_path: Path
) -> None:
    path = _file(tmp_path, "bad.toml", text)
    message = _one_line_error(lambda: toolbox.load_config(path), culprit)
    assert message.startswith(path)


def test_every_point_of_a_search_box_is_a_gain_the_toolbox_accepts() -> None:
    """Search bounds obey the gain range, so a tuned design is always one that
    simulate and the export accept: PID's ki may be exactly 0 or tiny (a gain that may
    be 0 ranges over [0, 1e6]), a strictly positive gain may not be tiny."""
    from toolbox.control.gains import gain_range
    from toolbox.control.settings import LAWS

    for law in LAWS.values():
        for spec in law.gain_specs:
            low, high = gain_range(spec)
            assert low <= spec.bounds[0] < spec.bounds[1] <= high
            assert low == (1e-6 if spec.strictly_positive else 0.0)
    res = toolbox.simulate(controller="pid", gains=[1.5, 1e-9, 0.0], scenarios="setpoint1")
    assert res.gains["ki"] == 1e-9


# --- round two: certificates, foreign plants, trials, manoeuvres, the export ---------


class _Plant:
    """A first-order yaw plant for ``validate``; ``bad`` replaces outputs from sample ``at``."""

    def __init__(self, bad: dict[str, Any] | None = None, at: int = 0) -> None:
        self.bad, self.at, self.k, self.psi, self.r = bad, at, 0, 0.0, 0.0

    def reset(self, start: Any) -> None:
        self.psi, self.r, self.k = start.psi, start.r, 0

    def advance(self, dt: float, delta_c: float) -> None:
        self.r += dt * (0.8 * delta_c - self.r)
        self.psi += dt * self.r
        self.k += 1

    def output(self) -> dict[str, Any]:
        out = {"psi": self.psi, "r": self.r, "v": 0.0}
        return {**out, **self.bad} if self.bad and self.k >= self.at else out


class _Exits(_Plant):
    def advance(self, dt: float, delta_c: float) -> None:
        raise SystemExit(3)


class _Numbered(_Plant):
    name = 5


def _motion_trial(**change: Any) -> Any:
    """A noise-free turn (:func:`test_trials.motion`) as a hand-made Trial."""
    import pandas as pd
    from test_trials import motion

    from toolbox.trials.trial import Trial

    frame = pd.DataFrame(motion())
    for col, f in change.items():
        frame[col] = f(frame[col].to_numpy())
    return Trial("hand-made", frame.dropna(axis=1, how="all"))


def _nan_at(x: np.ndarray, k: int = 40) -> np.ndarray:
    y = x.astype(float)
    y[k] = math.nan
    return y


def _validate(plant: Any, **kw: Any) -> Any:
    return toolbox.validate(plant, None, CFG, disturbance=False, **kw)


def _cert(**kw: Any) -> Any:
    from toolbox.certificate.settings import CertificateSettings

    return CertificateSettings(**kw)


def _manoeuvre(**kw: Any) -> Any:
    from toolbox.trials.manoeuvres import Manoeuvre

    return Manoeuvre(**kw)


def _run_manoeuvre(m: Any = None, model: Any = None, dt: Any = 0.01) -> Any:
    from toolbox.trials.manoeuvres import Manoeuvre, run_manoeuvre

    model = toolbox.SwayYawModel.from_settings(CFG.plant) if model is None else model
    return run_manoeuvre(Manoeuvre("turn") if m is None else m, model, dt)


def _frame(**change: Any) -> Any:
    import pandas as pd

    n = 100
    data = {"t": np.arange(n) * 0.1, "psi": np.zeros(n), "psi_d": np.zeros(n),
            "delta": np.zeros(n)}  # fmt: skip
    return pd.DataFrame({**data, **change})


G = [0.5, 0.5, 1.5, 1.0]
ROUND_TWO: list[tuple[str, Callable[[], Any]]] = [
    # a bool or a string is not a number, in settings and from a plant alike
    ("tune: certify = 'no'", lambda: toolbox.tune(CFG, certify="no", budget=40)),  # type: ignore[arg-type]
    ("plant.rudder_max_deg = True", lambda: replace(CFG.plant, rudder_max_deg=True)),
    (
        "sensors.heading_noise_deg = True",
        lambda: replace(CFG, sensors=replace(CFG.sensors, heading_noise_deg=True)),
    ),
    (
        "disturbance.omega = True",
        lambda: replace(CFG, disturbance=replace(CFG.disturbance, omega=True)),
    ),
    ("output() psi = '0.0' is not a real number", lambda: _validate(_Plant({"psi": "0.0"}))),
    ("output() beta = True is not a real number", lambda: _validate(_Plant({"beta": True}))),
    ("plant _Numbered: name = 5", lambda: _validate(_Numbered())),
    ("design = 3.5 must be gains", lambda: toolbox.validate(_Plant(), 3.5, CFG)),
    (
        "simulation.scenarios = 'setpoint1': expected a list",
        lambda: replace(CFG.simulation, scenarios="setpoint1"),
    ),
    (
        "test_api_bad_inputs.py is a file, expected a folder of runs",
        lambda: toolbox.validate(_Plant(), "latest", logs=__file__),
    ),
    ("certify: cfg", lambda: toolbox.certify({}, G)),  # type: ignore[arg-type]
    ("certify: cfg", lambda: toolbox.certify("engineering", G)),  # type: ignore[arg-type]
    ("controller = 'lqr'", lambda: toolbox.certify(CFG, G, controller="lqr")),
    ("objective", lambda: toolbox.certify(CFG, G, objective=1)),  # type: ignore[arg-type]
    ("certificate.seed = 1180591620717411303424", lambda: toolbox.certify(CFG, G, seed=2**70)),
    ("certificate.plants = '90'", lambda: toolbox.certify(CFG, G, plants="90")),  # type: ignore[arg-type]
    ("certificate.epsilon = '0.05'", lambda: _cert(epsilon="0.05")),
    ("certificate.plants = 90.5", lambda: _cert(plants=90.5)),
    ("certificate.seed = None", lambda: _cert(seed=None)),
    ("certificate.confidence", lambda: _cert(confidence=1.0)),
    ("psi = nan right after reset", lambda: _validate(_Plant({"psi": math.nan}))),
    ("r = inf right after reset", lambda: _validate(_Plant({"r": math.inf}))),
    ("r = nan at t = 2 s of setpoint1", lambda: _validate(_Plant({"r": math.nan}, at=200))),
    ("advance() raised SystemExit", lambda: _validate(_Exits())),
    ("name", lambda: _validate(_Plant(), name=1)),
    ("from_run latest: logs = 1", lambda: toolbox.validate(_Plant(), "latest", logs=1)),  # type: ignore[arg-type]
    ("show no measurement noise", lambda: _identify([_motion_trial()])),
    ("(r) has 1 NaN", lambda: _identify([_motion_trial(r=_nan_at)])),
    ("not increasing", lambda: _identify([_motion_trial(t=lambda t: t[::-1].copy())])),
    ("no delta_cmd signal", lambda: _identify([_motion_trial(delta_cmd=lambda x: x * np.nan)])),
    ("surge speed u = 0 m/s", lambda: _identify([_motion_trial(u=lambda u: 0 * u)])),
    ("folds = '3'", lambda: _identification().identify.IdentificationSettings(folds="3")),
    ("(psi) has 1 NaN", lambda: _compare(_motion_trial(psi=_nan_at))),
    ("rudder_deg = '20'", lambda: _manoeuvre(kind="zigzag", rudder_deg="20")),
    ("harmonics = 2.5", lambda: _manoeuvre(kind="multisine", harmonics=2.5)),
    ("run_manoeuvre: dt", lambda: _run_manoeuvre(dt=0.0)),
    ("run_manoeuvre: dt", lambda: _run_manoeuvre(dt="0.01")),
    ("model", lambda: _run_manoeuvre(model="remus100")),
    ("run_manoeuvre: m", lambda: _run_manoeuvre(m="turn")),
    ("command_rate_max = inf", lambda: _export(command_rate_max=math.inf)),
    ("ToolboxPlant: model", lambda: toolbox.ToolboxPlant({})),  # type: ignore[arg-type]
    ("ToolboxPlant.from_config: cfg", lambda: toolbox.ToolboxPlant.from_config({})),  # type: ignore[arg-type]
    ("psi has 1 NaN", lambda: toolbox.trace_metrics(_frame(psi=_nan_at(np.zeros(100))))),
    ("column 'delta' (delta) is not numeric", lambda: toolbox.trace_metrics(_frame(delta="x"))),
    (
        "(step -0.1 s at t = 9.6 s",
        lambda: toolbox.trace_metrics(_frame(t=np.arange(100)[::-1] * 0.1)),
    ),
]


def _identify(trials: Any) -> Any:
    return _identification().identify.identify(trials)


def _compare(trial: Any) -> Any:
    from conftest import vehicle_toml

    from toolbox.identification.vehicle import load_vehicle

    vehicle = Path("vehicle.toml")
    vehicle.write_text(vehicle_toml())
    loaded = load_vehicle(vehicle)
    vehicle.unlink()  # the check under test comes after: nothing may be left
    return _identification().compare.compare_model(loaded, [trial])


def _export(**kw: Any) -> Any:
    return __import__("toolbox.export").export.export_design(_design(), "hc", **kw)


@pytest.mark.parametrize(("culprit", "call"), ROUND_TWO, ids=[c for c, _ in ROUND_TWO])
def test_round_two_front_doors_refuse_in_one_line_and_make_nothing(
    culprit: str, call: Callable[[], Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _refused_making_nothing(call, culprit, tmp_path, monkeypatch)


def _refused_making_nothing(
    call: Callable[[], Any], culprit: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``call`` in an empty working folder: a one-line ConfigError (or PlantError)
    naming ``culprit``, no numpy warning on the way, and the folder still empty."""
    from toolbox.errors import PlantError

    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises((ConfigError, PlantError)) as info:
            call()
    message = str(info.value)
    assert "\n" not in message and culprit in message, message
    assert os.listdir(tmp_path) == []


def test_round_two_files_refuse_in_one_line(tmp_path: Path) -> None:
    """A zero-length MCAP and an infinite sample in a bag, through load_trials; a vehicle
    file whose interval level is not a probability."""
    from conftest import vehicle_toml
    from test_trials import motion, write_bag

    from toolbox.identification.vehicle import load_vehicle
    from toolbox.trials import load_trials

    (tmp_path / "zero.mcap").write_bytes(b"")
    m = motion()
    m["u"][70] = math.inf
    bag = write_bag(tmp_path / "inf_bag", m)
    vehicle = tmp_path / "v.toml"
    vehicle.write_text(vehicle_toml().replace("level = 0.95", "level = 1.5"))
    before = sorted(os.listdir(tmp_path))
    _one_line_error(lambda: load_trials([tmp_path / "zero.mcap"]), "empty file (0 bytes)")
    _one_line_error(lambda: load_trials([bag]), "twist.twist.linear.x (u) has 1 NaN or infinite")
    _one_line_error(lambda: load_vehicle(vehicle), "vehicle.level = 1.5")
    assert sorted(os.listdir(tmp_path)) == before


def test_rounding_is_not_measurement_noise() -> None:
    """A signal whose only 'noise' is the rounding of its numbers (a noise-free log
    written as decimals) is refused like one with none, not fitted with absurdly
    narrow intervals; the noisy signals beside it are not named."""
    rng = np.random.default_rng(7)

    def noisy(x: np.ndarray) -> np.ndarray:
        return x + 1e-4 * rng.standard_normal(x.size)

    def rounded(x: np.ndarray) -> np.ndarray:
        return 0.3 + 1e-16 * rng.standard_normal(x.size)

    trial = _motion_trial(v=rounded, r=noisy, psi=noisy, delta=noisy)
    message = _one_line_error(lambda: _identify([trial]), "the trials' v show no measurement")
    assert "(v_m_s)" in message and "r_deg_s" not in message
    assert "at most 1e-09 of the signal" in message  # [noise] floor, its default
    noise = _identification().settings.NoiseSettings
    _one_line_error(lambda: noise(floor=0.5), "noise.floor = 0.5 is out of range")


# --- round three: trace_metrics' inputs, the recordings' filters, ask/tell ------------


def _step_frame(**change: Any) -> Any:
    """400 samples at 10 ms of a 10 deg step (``None`` drops a column)."""
    import pandas as pd

    n = 400
    t = np.arange(n) * 0.01
    data = {"t": t, "psi": np.radians(10.0) * (1.0 - np.exp(-t / 0.5)),
            "psi_d": np.full(n, np.radians(10.0)), "delta": np.zeros(n)}  # fmt: skip
    data.update(change)
    return pd.DataFrame({k: v for k, v in data.items() if v is not None})


T = np.zeros(10)
TRACES: list[tuple[str, Callable[[], Any]]] = [
    (
        "column 'psi' (psi) holds complex numbers",
        lambda: toolbox.trace_metrics(_step_frame(psi=np.zeros(400) + 0j)),
    ),
    ("trace_metrics: psi_d = 1j must be real", lambda: _no_ref(psi_d=1j)),
    (
        "psi_d has 10 samples, t has 400",
        lambda: _no_ref(psi_d=np.zeros(10)),
    ),
    (
        "psi has 9 samples, t has 10",
        lambda: toolbox.trace_metrics(
            {"t": np.arange(10) * 0.1, "psi": np.zeros(9), "psi_d": np.zeros(10), "delta": 0 * T}
        ),
    ),
    (
        "command_deg = 'nan' is out of range (allowed: a finite number)",
        lambda: toolbox.trace_metrics(_step_frame(), command_deg=math.nan),
    ),
    (
        "command_deg = inf",
        lambda: toolbox.trace_metrics(_step_frame(), command_deg=math.inf),
    ),
    (
        "psi_d given and the data has its own reference column 'psi_d'",
        lambda: toolbox.trace_metrics(_step_frame(), psi_d=np.radians(30.0)),
    ),
    (
        "psi_d given and the data has its own reference column 'psi_ref'",
        lambda: toolbox.trace_metrics(
            _step_frame(psi_d=None, psi_ref=np.zeros(400)), psi_d=np.radians(30.0)
        ),
    ),
]


def _no_ref(**kw: Any) -> Any:
    return toolbox.trace_metrics(_step_frame(psi_d=None), **kw)


@pytest.mark.parametrize(("culprit", "call"), TRACES, ids=[c for c, _ in TRACES])
def test_trace_metrics_refuses_a_bad_trace_in_one_line(
    culprit: str, call: Callable[[], Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _refused_making_nothing(call, culprit, tmp_path, monkeypatch)


def test_a_trace_with_its_reference_given_once_is_measured_as_before() -> None:
    """The reference as a column, as one number or as an array gives the same row."""
    frame = _step_frame()
    rows = [
        toolbox.trace_metrics(frame).row,
        toolbox.trace_metrics(_step_frame(psi_d=None), psi_d=np.radians(10.0)).row,
        toolbox.trace_metrics(_step_frame(psi_d=None), psi_d=frame["psi_d"].to_numpy()).row,
    ]
    assert rows[0] == rows[1] == rows[2]
    assert math.isfinite(rows[0]["overshoot_pct"])


def test_a_trace_without_a_step_does_not_meet_the_step_requirements_silently() -> None:
    """No step (target = start heading): overshoot cannot be measured; with a limit on
    it the requirement is not met and says why, and the trace is not deployable. The
    requirements the trace does measure keep their verdicts."""
    n = 400
    hold = _step_frame(psi=np.zeros(n), psi_d=np.zeros(n))
    rep = toolbox.trace_metrics(hold, "engineering")
    assert math.isnan(rep.metrics["overshoot_pct"])
    block = rep.to_dict()
    rows = {r["name"]: r for r in block["requirements"]}
    assert not rows["overshoot_pct"]["met"]
    assert rows["settling_time_s"]["met"]  # no limit (inf)
    assert rows["final_max_abs_error_deg"]["met"] and rows["final_rudder_p2p_deg"]["met"]
    assert not rep.deployable and not block["deployable"]
    assert block["deployable_reasons"] == [
        "overshoot: not measured (no step: the target is the start heading)"
    ]
    assert rep.requirements.violation[0] == math.inf
    # with no limit on the step requirements, the hold trace is judged on the rest
    off = replace(rep.config, requirements=replace(rep.config.requirements, overshoot_pct=math.inf))
    assert toolbox.trace_metrics(hold, off).deployable


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """``one``: a logs folder with one run of setpoint1 (``run``: its folder); ``two``:
    one with two."""
    base = tmp_path_factory.mktemp("recorded")
    cfg = replace(CFG, simulation=replace(CFG.simulation, scenarios=("setpoint1",)))
    run = toolbox.simulate(cfg).record(base / "one", plot=False)["run_dir"]
    for _ in range(2):
        toolbox.simulate(cfg).record(base / "two", plot=False)
    return {"one": base / "one", "run": Path(run), "two": base / "two"}


TOPICS = "(recorded: /auv/reference, /auv/state, /controller/state, /env/disturbance, /sensors)"
#: (culprit, call on the recorded folders)
RECORDINGS: list[tuple[str, Callable[[dict[str, Path]], Any]]] = [
    (
        "scenario 'nope' was not recorded (recorded: setpoint1)",
        lambda r: toolbox.load_topic(r["one"], "/auv/state", scenarios=["nope"]),
    ),
    (
        "scenario 'nope' was not recorded (recorded: setpoint1)",
        lambda r: toolbox.load_run(r["run"], scenarios=["nope"]),
    ),
    (
        f"no topic /auv/stat in the selected runs {TOPICS}",
        lambda r: toolbox.load_topic(r["one"], "/auv/stat"),
    ),
    (
        f"no topic /nope in the selected runs {TOPICS}",
        lambda r: toolbox.load_run(r["run"], topics=["/nope"]),
    ),
    ("holds 2 runs, expected one", lambda r: toolbox.load_run(r["two"])),
    ("holds 0 runs, expected one", lambda r: toolbox.load_run(r["run"] / "no-run")),
]


@pytest.mark.parametrize(("culprit", "call"), RECORDINGS, ids=[c for c, _ in RECORDINGS])
def test_a_filter_naming_nothing_recorded_is_refused_in_one_line(
    recorded: dict[str, Path], culprit: str, call: Callable[[dict[str, Path]], Any]
) -> None:
    (recorded["run"] / "no-run").mkdir(exist_ok=True)
    before = sorted(str(p) for p in recorded["one"].parent.rglob("*"))
    _one_line_error(lambda: call(recorded), culprit)
    assert sorted(str(p) for p in recorded["one"].parent.rglob("*")) == before


def test_a_filter_that_matches_no_sample_is_an_empty_frame(recorded: dict[str, Path]) -> None:
    """A recorded topic and scenario outside the time window: empty, as documented; and
    a logs folder holding one run is that run."""
    empty = toolbox.load_topic(recorded["one"], "/auv/state", scenarios=["setpoint1"], start=1e6)
    assert empty.empty and list(empty.columns) == ["run_id", "scenario", "timestamp", "t"]
    run = toolbox.load_run(recorded["run"])
    assert toolbox.load_run(recorded["one"])["/auv/state"].equals(run["/auv/state"])


def _asked() -> Any:
    run = toolbox.make_optimizer("sar").start([[0.0, 1.0]], 100, np.random.default_rng(0))
    return run, run.ask()


def _tell(cv: Callable[[int], Any]) -> Any:
    run, X = _asked()
    return run.tell(np.zeros(len(X)), cv(len(X)))


def _minimize_nan_violation() -> Any:
    from toolbox.optim.feasibility import Scored

    def fun(X: np.ndarray) -> Scored:
        return Scored(np.zeros(len(X)), np.full(len(X), np.nan))

    return toolbox.make_optimizer("sar").minimize(fun, [[0.0, 1.0]], 100, np.random.default_rng(0))


ASK_TELL: list[tuple[str, Callable[[], Any]]] = [
    ("got NaN for candidate 0", lambda: _tell(lambda n: np.full(n, np.nan))),
    ("got NaN for candidate 2", lambda: _tell(lambda n: [0.0, 1.0, np.nan] + [0.0] * (n - 3))),
    ("constraint violation must be >= 0", lambda: _tell(lambda n: np.full(n, -1.0))),
    ("got NaN for candidate 0", _minimize_nan_violation),
    (
        "sar: tell() without a pending ask() (call ask() first)",
        lambda: toolbox.make_optimizer("sar").start([[0, 1]], 100, RNG).tell(np.zeros(10)),
    ),
]


@pytest.mark.parametrize(("culprit", "call"), ASK_TELL, ids=[c for c, _ in ASK_TELL])
def test_ask_tell_refuses_a_bad_tell_in_one_line(culprit: str, call: Callable[[], Any]) -> None:
    _one_line_error(call, culprit)


def test_a_refused_tell_books_nothing_and_an_infinite_violation_ranks_worst() -> None:
    run, X = _asked()
    with pytest.raises(ConfigError):
        run.tell(np.zeros(len(X)), np.full(len(X), np.nan))
    assert run.n_evaluations == 0 and run.last is None and run.ask() is X  # still pending
    cv = np.zeros(len(X))
    cv[0] = math.inf  # not measured (e.g. a response that never settles): worst, allowed
    info = run.tell(np.arange(len(X), dtype=float), cv)
    assert info.best_cost == 1.0 and info.best_violation == 0.0
