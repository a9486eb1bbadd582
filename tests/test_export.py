"""The exported C is the step API's controller, bit for bit.

Every law and discretisation the toolbox has (and its options: the first-order SMC's
switching with and without the speed schedule, the PID's schedule with each
feed-forward), with and without a command rate limit, with and without the prefilter (linear
and limited), at 100 and 50 Hz, off the design speed, and for an identified vehicle
whose nominal model has speed parts, is exported, compiled once with the strict flags
the export promises (warnings as errors, ``-Wconversion -Wdouble-promotion``) and called
through ``ctypes`` beside ``HeadingController`` built from the same design: over long
random input sequences (speeds across the design's range, saturating commands, the
implicit law's two branches, bad samples) and over the scenarios' own inputs, every
output, raw command and fault flag is the same double (``==``, so ``0.0`` and ``-0.0``
count as equal; in practice the arrays are bitwise equal too).
"""

from __future__ import annotations

import functools
import json
import math
import shutil
import subprocess
import tempfile
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import toolbox
from toolbox.cli import main
from toolbox.control.factory import make_law
from toolbox.control.fosmc import SWITCHING
from toolbox.control.sample import INPUT_RANGES, INPUTS
from toolbox.control.schedule import FEEDFORWARDS, SCHEDULES
from toolbox.control.settings import CONTROLLERS
from toolbox.control.sosmc import DISCRETISATIONS
from toolbox.export import export_design
from toolbox.export.native import STRICT_FLAGS, NativeController, compile_shared
from toolbox.identification.vehicle import VehicleModel, apply_vehicle
from toolbox.plant.coefficients import ExtendedCoefficients, load_coefficients
from toolbox.plant.model import SwayYawModel
from toolbox.sim.closed_loop import Trajectories
from toolbox.sim.controller import HeadingController
from toolbox.sim.design import Design
from toolbox.sim.scenarios import Prefilter, Scenario
from toolbox.sim.setup import build_closed_loop
from toolbox.sim.signals import ScenarioSignals
from toolbox.sim.vehicle_fit import fit_to_vehicle

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
#: The scenario replayed: a 30 deg turn and some holding.
TURN = Scenario("turn", duration=8.0, command_deg=30.0)


#: The designs of the cases by name (:meth:`Case.design`).
_DESIGNS: dict[str, Design] = {}


@dataclass(frozen=True)
class Case:
    """One exported design: a law with its options, on a profile.

    ``law_options`` go to ``[controller.<kind>]``, ``controller_options`` to
    ``[controller]``, ``plant_options`` to ``[plant]``, ``prefilter`` (``None``: off)
    to ``[simulation.prefilter]``; ``gains`` replace the configured ones. ``vehicle``:
    the plant is :func:`vehicle_file` (as ``--vehicle`` applies it; ``"fit"``: with the
    prefilter ``--vehicle`` fits to it).
    """

    name: str
    kind: str
    law_options: dict[str, Any]
    controller_options: dict[str, Any]
    command_rate_deg_s: float | None = None
    prefilter: dict[str, float] | None = None
    profile: str = "engineering"
    plant_options: dict[str, Any] = field(default_factory=dict)
    gains: tuple[float, ...] | None = None
    vehicle: str = ""

    def design(self) -> Design:
        """The case's design (made once: a vehicle's scenario fit takes a while)."""
        if self.name not in _DESIGNS:
            _DESIGNS[self.name] = self._make_design()
        return _DESIGNS[self.name]

    def _make_design(self) -> Design:
        cfg = toolbox.load_profile(self.profile)
        if self.vehicle:
            cfg = apply_vehicle(cfg, vehicle_file())
        ctl = replace(cfg.controller, kind=self.kind, **self.controller_options)
        table = replace(getattr(ctl, self.kind), **self.law_options)
        ctl = replace(ctl, **{self.kind: table})
        pre = (
            Prefilter(enabled=False)
            if self.prefilter is None
            else Prefilter(True, **self.prefilter)
        )
        if self.vehicle == "fit":
            pre = fit_to_vehicle(cfg).config.simulation.prefilter
        sim = replace(cfg.simulation, prefilter=pre, custom=(TURN,))
        plant = replace(cfg.plant, **self.plant_options)
        cfg = replace(cfg, plant=plant, controller=ctl, simulation=sim)
        return Design.from_config(cfg, self.gains, source=self.name)

    @property
    def command_rate(self) -> float | None:
        return None if self.command_rate_deg_s is None else math.radians(self.command_rate_deg_s)

    def controller(self) -> HeadingController:
        ctrl = self.design().controller()
        if self.command_rate is None:
            return ctrl
        act = replace(ctrl.actuator, command_rate_max=self.command_rate)
        return HeadingController(
            ctrl.law, ctrl.gains, act, nominal_speed=ctrl.nominal_speed,
            reference=ctrl.reference_model, speed_parts=ctrl.speed_parts,
        )  # fmt: skip


@functools.cache
def vehicle_file() -> Path:
    """An identified vehicle's file with every term of the extended family: REMUS 100
    with part of its linear damping independent of the speed (``Yv``, ``Yr``, ``Nv``,
    ``Nr``; so the nominal model is not simply ``C1h ~ U``) and a cross-flow coupling."""
    c = load_coefficients("remus100")
    extra = {"Yv": 0.75 * c.Yuv, "Nv": 0.75 * c.Nuv, "Yr": 0.45 * (c.Yur - c.m),
             "Nr": 0.75 * c.Nur, "Nvr": -9.7}  # fmt: skip
    hull = ExtendedCoefficients(**{**asdict(c), "name": "extended", **extra})
    folder = Path(_VEHICLE_DIR.name)
    vehicle = VehicleModel(hull, 0.1, math.inf, math.radians(15.0), (0.9, 2.1),
                           servo_box={"T_delta": (0.09, 0.11)})  # fmt: skip
    return vehicle.save(folder / "extended.toml")


_VEHICLE_DIR = tempfile.TemporaryDirectory(prefix="sosmc-export-vehicle-")


def law_variants() -> list[tuple[str, str, dict[str, Any]]]:
    """Every law and every setting of its structure the toolbox has: the super-twisting
    law's discretisations, the first-order SMC's switching functions with and without
    the speed schedule, the PID's schedules with each feed-forward."""
    table = {
        "sosmc": [{"discretisation": d} for d in DISCRETISATIONS],
        "fosmc": [{"switching": s, "schedule": h} for s in SWITCHING for h in SCHEDULES],
        "pid": [{"schedule": h, "feedforward": f} for h in SCHEDULES for f in FEEDFORWARDS],
    }
    assert set(table) == set(CONTROLLERS), "a new law: add its settings here"
    return [
        (f"{kind}-{'-'.join(map(str, opts.values()))}", kind, opts)
        for kind, variants in table.items()
        for opts in variants
    ]


#: The prefilter with the turn-rate and acceleration limits ``--vehicle`` fits.
LIMITED = {"rate_max_deg_s": 6.0, "accel_max_deg_s2": 1.5}
#: The engineering profile's scheduled laws away from their design speed (sigma != 1).
OFF_DESIGN = {"speed": 1.2}

CASES: list[Case] = [
    Case(f"{name}-{'rate' if rate else 'norate'}", kind, opts, {}, rate)
    for name, kind, opts in law_variants()
    for rate in (None, 20.0)
] + [
    Case("sosmc-prefilter", "sosmc", {"discretisation": "implicit"}, {}, None, {}),
    Case("pid-prefilter-rate", "pid", {}, {}, 30.0, {}),
    Case("sosmc-50hz", "sosmc", {}, {"rate_hz": 50.0}, 20.0, {}),
    Case("sosmc-no-beta", "sosmc", {}, {"use_beta": False}),
    Case(
        "fosmc-tanh-no-beta-paper",
        "fosmc",
        {"switching": "tanh"},
        {"use_beta": False},
        profile="paper",
    ),
    Case("pid-no-anti-windup", "pid", {}, {"anti_windup": False}),
    Case("sosmc-explicit-paper", "sosmc", {}, {}, profile="paper"),
    Case("pid-plain-paper", "pid", {}, {}, profile="paper"),
    # The scheduled laws: off their design speed, without the sideslip, at 50 Hz,
    # behind the vehicle-fitted (limited) prefilter, with a tiny integral gain.
    Case("fosmc-speed-off-design", "fosmc", {}, {}, None, None, plant_options=OFF_DESIGN),
    Case("pid-speed-model-off-design-rate", "pid", {}, {}, 20.0, plant_options=OFF_DESIGN),
    Case("pid-none-model-no-beta", "pid", {"schedule": "none"}, {"use_beta": False}),
    Case("pid-speed-model-no-beta-rate", "pid", {}, {"use_beta": False}, 20.0),
    Case("fosmc-speed-50hz-limited", "fosmc", {}, {"rate_hz": 50.0}, 20.0, LIMITED),
    Case("pid-speed-reference-limited", "pid", {"feedforward": "reference"}, {}, None, LIMITED),
    Case("sosmc-implicit-limited-rate", "sosmc", {}, {}, 20.0, LIMITED),
    Case("pid-speed-model-scaled", "pid", {}, {"nominal_scale": (0.8, 1.2, 0.7)}, None),
    # An identified vehicle (extended family): its nominal model and speed parts, as
    # --vehicle gives them, with the prefilter --vehicle fits.
    Case("sosmc-vehicle-fit-rate", "sosmc", {}, {}, 20.0, vehicle="fit"),
    Case("pid-speed-model-vehicle", "pid", {}, {}, None, vehicle="plain"),
    Case("fosmc-speed-vehicle-fit", "fosmc", {}, {}, None, vehicle="fit"),
    Case(
        "pid-none-reference-vehicle-off-design",
        "pid",
        {"schedule": "none", "feedforward": "reference"},
        {},
        20.0,
        plant_options=OFF_DESIGN,
        vehicle="plain",
    ),
    Case(
        "pid-none-none-tiny-ki",
        "pid",
        {"schedule": "none", "feedforward": "none"},
        {},
        None,
        gains=(4.078, 4.542e-07, 9.999),
    ),
]
IDS = [c.name for c in CASES]


@pytest.fixture(scope="module")
def library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Every case exported (prefix ``c<i>``) and compiled into one library, once."""
    root = tmp_path_factory.mktemp("exports")
    sources = [
        export_design(case.design(), root / case.name, f"c{i}", case.command_rate).source
        for i, case in enumerate(CASES)
    ]
    return compile_shared(sources, root / "exports.so")


@pytest.fixture(scope="module")
def simulations() -> dict[str, tuple[Trajectories, ScenarioSignals]]:
    """The simulator's traces of each distinct design over :data:`TURN`, by config digest."""
    out: dict[str, tuple[Trajectories, ScenarioSignals]] = {}
    for case in CASES:
        design = case.design()
        if design.digest not in out:
            loop = build_closed_loop(design.config, scenarios=("turn",))
            gains = np.array(list(design.gains.values()))[None, :]
            out[design.digest] = (loop.simulate(gains)[0], loop.signals[0])
    return out


def native(library: Path, case: Case) -> NativeController:
    return NativeController(library, f"c{CASES.index(case)}")


def random_inputs(n: int, seed: int, bad_share: float = 0.0) -> np.ndarray:
    """``(n, 7)`` inputs: headings around the reference, rates that saturate the
    rudder now and then, speeds across and beyond the design's range, and a share
    of bad values (NaN, inf, out of range) in random places."""
    rng = np.random.default_rng(seed)
    u = np.stack(
        [
            rng.normal(0.0, 0.6, n),
            rng.normal(0.0, 0.15, n),
            rng.normal(0.0, 0.03, n),
            rng.normal(0.0, 0.6, n),
            rng.normal(0.0, 0.05, n),
            rng.normal(0.0, 0.02, n),
            rng.uniform(0.8, 2.2, n),
        ],
        axis=1,
    )
    calm = rng.random(n) < 0.3  # near the surface: the implicit law's inside branch
    u[calm, 0] = u[calm, 3] + rng.normal(0.0, 1e-4, calm.sum())
    u[calm, 1] = u[calm, 4] + rng.normal(0.0, 1e-4, calm.sum())
    bad = np.argwhere(rng.random(u.shape) < bad_share)
    choices = [math.nan, math.inf, -math.inf, 1e7, -25.0, 0.0]
    for i, j in bad:
        u[i, j] = choices[rng.integers(len(choices))]
    return u


def compare(ctrl: HeadingController, c: NativeController, u: np.ndarray) -> dict[str, np.ndarray]:
    """Feed both the same inputs; each sample's output, raw command and faults."""
    out = {k: np.empty(len(u)) for k in ("py", "c", "py_raw", "c_raw")}
    faults_py, faults_c = [], []
    for k, row in enumerate(u):
        out["py"][k] = ctrl.step(*row[:6], speed=row[6])
        out["c"][k] = c.step(*row)
        out["py_raw"][k], out["c_raw"][k] = ctrl.command.raw, c.raw
        faults_py.append(ctrl.fault)
        faults_c.append(c.fault)
    assert faults_py == faults_c
    return out


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_the_c_reproduces_the_step_api_on_random_inputs(library: Path, case: Case) -> None:
    ctrl, c = case.controller(), native(library, case)
    out = compare(ctrl, c, random_inputs(2500, seed=CASES.index(case), bad_share=0.002))
    assert np.array_equal(out["py"], out["c"]) and np.array_equal(out["py_raw"], out["c_raw"])
    assert np.isfinite(out["c"]).all() and ctrl.faults == c.held > 0
    limit = ctrl.actuator.delta_max
    assert np.abs(out["c"]).max() <= limit < np.abs(out["c_raw"]).max(), "saturates"
    if case.command_rate is not None:
        steps = np.abs(np.diff(out["c"]))
        assert steps.max() <= case.command_rate * ctrl.dt * (1 + 1e-12)
        assert np.isclose(steps.max(), case.command_rate * ctrl.dt), "the rate limit acted"


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_the_c_reproduces_the_simulation_on_the_scenario(
    library: Path, simulations: dict[str, tuple[Trajectories, ScenarioSignals]], case: Case
) -> None:
    """The inputs the controller sees in ``simulate`` (noisy measurements, the
    scenario's reference) give the simulation's commands, in C too."""
    design = case.design()
    tr, sig = simulations[design.digest]
    k = np.arange(0, sig.n_steps, sig.hold)
    speed = np.full(k.size, design.config.plant.speed)
    beta = tr.traces["beta"][0, k] + sig.noise[: k.size, 2]
    u = np.stack([tr.traces["psi_meas"][0, k], tr.traces["r_meas"][0, k], beta,
                  *sig.ref[:, k], speed], axis=1)  # fmt: skip
    ctrl, c = case.controller(), native(library, case)
    if ctrl.reference_model is not None:  # the controller's own prefilter, at its rate
        refs = [c.reference(math.radians(20.0 if i < k.size // 2 else 30.0)) for i in range(k.size)]
        py_refs = [ctrl.reference(math.radians(20.0 if i < k.size // 2 else 30.0))
                   for i in range(k.size)]  # fmt: skip
        assert refs == [tuple(r) for r in py_refs]
        u[:, 3:6] = np.array(refs)
    out = compare(ctrl, c, u)
    assert np.array_equal(out["py"], out["c"]) and np.array_equal(out["py_raw"], out["c_raw"])
    if ctrl.reference_model is None and case.command_rate is None:
        # exactly the simulation's commands (numpy's tanh aside: ulps)
        tanh = case.law_options.get("switching") == "tanh" and case.kind == "fosmc"
        np.testing.assert_allclose(
            out["c_raw"], tr.traces["delta_c"][0, k], rtol=0, atol=1e-12 if tanh else 0
        )


@pytest.mark.parametrize("name", ["sosmc-implicit-rate", "pid-prefilter-rate"])
def test_nan_and_inf_hold_the_last_command_in_c_as_in_python(library: Path, name: str) -> None:
    case = CASES[IDS.index(name)]
    ctrl, c = case.controller(), native(library, case)
    good = random_inputs(400, seed=7)
    for k in range(50):
        ctrl.step(*good[k, :6], speed=good[k, 6])
        c.step(*good[k])
    held = c.step(*good[49])  # the command a bad sample holds
    ctrl.step(*good[49, :6], speed=good[49, 6])
    z = ctrl.get_state().integrators
    read = [n for n, r in zip(INPUTS, ctrl.reads, strict=True) if r]
    for j, name in enumerate(INPUTS):
        for bad in (math.nan, math.inf, -math.inf, INPUT_RANGES[j][1] * 2 + 1):
            row = good[49].copy()
            row[j] = bad
            out = c.step(*row)
            assert out == ctrl.step(*row[:6], speed=row[6]) and math.isfinite(out)
            assert c.fault == ctrl.fault == ((name,) if name in read else ())
            if name in read:
                assert out == held and ctrl.get_state().integrators == z, "held"
            else:  # an input the law does not read: a good sample, which moves on
                held, z = out, ctrl.get_state().integrators
    assert c.held == ctrl.faults == 4 * len(read)
    assert c.step(*good[50]) == ctrl.step(*good[50, :6], speed=good[50, 6]) and c.fault == ()
    ref = c.reference(math.nan)
    assert ref == tuple(ctrl.reference(math.nan)) and c.fault == ("psi_cmd",) == ctrl.fault
    c.reset_reference(0.7)
    ctrl.reset_reference(0.7)
    for cmd in (math.inf, 0.9, math.nan, 0.9):
        assert c.reference(cmd) == tuple(ctrl.reference(cmd)) and c.fault == ctrl.fault


def test_the_strict_flags_compile_every_case_also_alone(library: Path) -> None:
    """One -c per file (the acceptance command), and clang when it is installed."""
    root = library.parent
    compilers = [cc for cc in ("gcc", "clang") if shutil.which(cc)]
    for case in CASES[:: max(1, len(CASES) // 4)]:
        for cc in compilers:
            i = CASES.index(case)
            cmd = [cc, *STRICT_FLAGS, "-c", str(root / case.name / f"c{i}.c"), "-o", "/dev/null"]
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.mark.skipif(shutil.which("clang") is None, reason="clang is not installed")
def test_a_clang_build_gives_the_same_doubles(library: Path) -> None:
    """The same exports built by clang (strict flags) agree with gcc's bit for bit."""
    root = library.parent
    sources = [root / case.name / f"c{i}.c" for i, case in enumerate(CASES)]
    other = compile_shared(sources, root / "exports-clang.so", compiler=shutil.which("clang"))
    u = random_inputs(1200, seed=11, bad_share=0.005)
    for case in CASES:
        a, b = native(library, case), native(other, case)
        for row in u:
            assert a.step(*row) == b.step(*row) and a.raw == b.raw and a.fault == b.fault
            assert a.reference(row[3]) == b.reference(row[3])


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_the_c_reproduces_the_step_api_on_very_long_sequences(library: Path, case: Case) -> None:
    ctrl, c = case.controller(), native(library, case)
    out = compare(ctrl, c, random_inputs(100_000, seed=100 + CASES.index(case), bad_share=1e-3))
    assert np.array_equal(out["py"], out["c"]) and np.array_equal(out["py_raw"], out["c_raw"])


@pytest.mark.parametrize("name", ["pid-speed-model-vehicle", "fosmc-speed-vehicle-fit"])
def test_on_a_vehicle_the_c_follows_the_speed_as_the_tuning_ensemble_does(
    library: Path, name: str
) -> None:
    """At a measured speed U the export's nominal model is the vehicle's linearisation
    at U, the model each ensemble member's controller of the tuning and the certificate
    has (``make_law`` at the drawn speed): the commands agree to a few ulps of the
    rudder limit (the model is the same numbers computed in another order), where the
    plain ``C1h ~ U`` scaling is degrees of rudder off."""
    case = CASES[IDS.index(name)]
    design = case.design()
    cfg, ctrl = design.config, design.controller()
    assert ctrl.speed_parts is not None and all(v != 0.0 for v in ctrl.speed_parts)
    c = native(library, case)
    worst, plain_gap = 0.0, 0.0
    for k, speed in enumerate(np.linspace(0.9, 2.1, 7)):
        model = SwayYawModel.from_settings(replace(cfg.plant, speed=float(speed)))
        member = HeadingController(make_law(cfg.controller, model, case.kind), ctrl.gains,
                                   ctrl.actuator)  # fmt: skip
        plain = HeadingController(ctrl.law, ctrl.gains, ctrl.actuator,
                                  nominal_speed=ctrl.nominal_speed)  # fmt: skip
        rng = np.random.default_rng(500 + k)  # small errors and rates: mostly unsaturated
        scale = [0.005, 0.01, 0.01, 0.6, 0.01, 0.005, 0.0]
        u = rng.normal(0.0, scale, (300, 7))
        u[:, 0] += u[:, 3]
        u[:, 6] = speed
        c.reset()
        got = np.array([c.step(*row) for row in u])
        want = np.array([member.step(*row[:6]) for row in u])
        far = np.array([plain.step(*row[:6], speed=row[6]) for row in u])
        inside = np.abs(want) < ctrl.actuator.delta_max
        assert inside.mean() > 0.5, "mostly unsaturated"
        worst = max(worst, float(np.abs(got - want).max()))
        plain_gap = max(plain_gap, float(np.abs(far - want)[inside].max()))
    ulp = float(np.spacing(ctrl.actuator.delta_max))  # 5.6e-17 rad at 15 deg
    assert worst <= VEHICLE_ULPS * ulp, worst / ulp
    assert plain_gap > math.radians(1.0), "the plain scaling is not the vehicle's model"


#: Largest distance of the vehicle export's command from the ensemble member's, in
#: ulps of the rudder limit (measured: 2, i.e. 1.1e-16 rad; docs/export.md).
VEHICLE_ULPS = 4


def test_export_vehicle_is_the_design_simulate_vehicle_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """``sosmc export --vehicle FILE`` exports the controller ``simulate --vehicle FILE``
    runs (same config digest: the vehicle's coefficients, servo and fitted prefilter),
    and its C is that run's ``HeadingController`` sample for sample at every speed."""
    one = tmp_path / "one_scenario.toml"
    one.write_text('[simulation]\nscenarios = ["setpoint1"]\n')
    design = ["--profile", "engineering", "--config", str(one), "--vehicle", str(vehicle_file()),
              "--controller", "pid", "--gains", "3.5,0.02,9.0"]  # fmt: skip
    logs = tmp_path / "logs"
    assert main(["simulate", *design, "--no-plot", "--json", "--logs", str(logs)]) == 0
    run = Path(json.loads(capsys.readouterr().out)["run_dir"]).name
    assert main(["export", *design, "--out", str(tmp_path / "d"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    ctrl = HeadingController.from_run(run, logs)
    assert ctrl.speed_parts is not None and ctrl.reference_model is not None, "fitted"
    assert summary["config_digest"] == run.rsplit("-", 1)[1]
    assert summary["speed_parts"] == list(ctrl.speed_parts)
    header = " ".join((tmp_path / "d" / "hc.h").read_text().replace(" * ", " ").split())
    assert f"--vehicle {vehicle_file()}" in header and "C1h_c = " in header
    c = NativeController(compile_shared([tmp_path / "d" / "hc.c"], tmp_path / "hc.so"))
    u = random_inputs(3000, seed=21, bad_share=0.002)
    u[:, 6] = np.clip(u[:, 6], 0.9, 2.1)
    out = compare(ctrl, c, u)
    assert np.array_equal(out["py"], out["c"]) and np.array_equal(out["py_raw"], out["c_raw"])
    for _ in range(600):
        assert c.reference(0.5) == tuple(ctrl.reference(0.5))
