"""Scenarios and a reference model fitted to what the vehicle can do."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from importlib import resources
from pathlib import Path

import pytest

import toolbox
from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.requirements.capability import holding, steady_turn
from toolbox.sim.feasible import InfeasibleError, infeasibilities
from toolbox.sim.settings import FitSettings
from toolbox.sim.vehicle_fit import VehicleFit, fit_basis, fit_to_vehicle, slowest_plant


def slow_vehicle_config(tmp_path: Path, rudder: float = 0.4) -> Config:
    """The engineering profile on the stable Nomoto set with a weaker rudder
    (about 4.5 deg/s at full rudder): a coefficient file in ``tmp_path``."""
    text = resources.files("toolbox.plant.data").joinpath("nomoto_stable.toml").read_text()
    data = tomllib.loads(text)
    lines = [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in data.items()]
    path = tmp_path / "slow.toml"
    path.write_text("\n".join(lines).replace("nomoto_stable", "slow") + "\n")
    weak = path.read_text()
    for key in ("Yuu_delta", "Nuu_delta"):
        weak = weak.replace(f"{key} = {data[key]!r}", f"{key} = {rudder * data[key]!r}")
    path.write_text(weak)
    cfg = toolbox.load_profile("engineering")
    return replace(cfg, plant=replace(cfg.plant, coefficients=str(path)))


@pytest.fixture(scope="module")
def slow(tmp_path_factory: pytest.TempPathFactory) -> tuple[Config, VehicleFit]:
    cfg = slow_vehicle_config(tmp_path_factory.mktemp("vehicle"))
    return cfg, fit_to_vehicle(cfg, FitSettings(basis="nominal", hold_share=1.0))


def test_a_slow_vehicle_gets_a_slow_reference_and_long_enough_runs(
    slow: tuple[Config, VehicleFit],
) -> None:
    cfg, fit = slow
    assert [f.scenario for f in infeasibilities(cfg)] == ["setpoint4"], "as configured: no"
    model = SwayYawModel.from_settings(cfg.plant)
    spare = model.delta_max - holding(model, cfg.disturbance).peak
    turn = steady_turn(model, 0.7 * spare)
    pre = fit.config.simulation.prefilter
    assert pre.enabled and pre.limits == pytest.approx((turn.turn_rate, turn.turn_accel))
    full = steady_turn(model, model.delta_max)
    assert 0.0 < pre.limits[0] < 0.7 * full.turn_rate, "a fraction of the full-rudder turn"
    names = fit.config.simulation.scenarios
    assert names == tuple(f"setpoint{i}_fit" for i in range(1, 5)), "all longer than 30 s"
    long90 = fit.config.simulation.available["setpoint4_fit"]
    assert long90.command_deg == 90.0 and long90.duration >= 90.0 / pre.rate_max_deg_s + 10.0
    assert long90.duration % 5.0 == 0.0
    assert infeasibilities(fit.config) == [], "fitted: some controller can meet them"
    d = fit.to_dict()
    assert d["turn_rate_deg_s"] == pytest.approx(pre.rate_max_deg_s)
    assert [s["fitted"] for s in d["scenarios"]] == list(names)


def test_the_fitted_reference_is_one_the_vehicle_follows(slow: tuple[Config, VehicleFit]) -> None:
    _, fit = slow
    sim = toolbox.simulate(fit.config, scenarios="setpoint1_fit")
    row = sim.rows[0]
    assert not row["diverged"] and abs(row["final_error_deg"]) < 0.5
    assert row["saturated_fraction"] < 0.2, "the reference leaves rudder to spare"


def test_a_vehicle_whose_rudder_only_holds_cannot_be_fitted() -> None:
    base = Config()
    cfg = replace(
        base,
        disturbance=replace(base.disturbance, bias=0.3, amplitude=0.8),
        uncertainty=replace(base.uncertainty, disturbance_scale=(0.0, 1.25)),  # within 1 rad/s^2
        campaign=replace(
            base.campaign,
            uncertainty=replace(base.campaign.uncertainty, disturbance_scale=(0.0, 1.25)),
        ),
    )
    with pytest.raises(InfeasibleError, match=r"^cannot fit scenarios to the vehicle: holding"):
        fit_to_vehicle(cfg, FitSettings(hold_share=1.0))
    fit = fit_to_vehicle(cfg)  # the default: the disturbance scaled to what the rudder holds
    assert fit.basis is None and fit.disturbance_factor < 1.0, "no ensemble: the nominal plant"
    assert fit.holding.peak == pytest.approx(0.8 * math.radians(15.0), rel=1e-12)
    assert fit.config.disturbance.amplitude == 0.8 * fit.disturbance_factor
    assert "the disturbance scaled by x" in fit.summary()


def test_the_reference_fits_the_slowest_plant_of_the_box(tmp_path: Path) -> None:
    cfg = slow_vehicle_config(tmp_path, rudder=1.0)  # the stable set, 2.2 deg/s at 1.3 m/s
    unc = replace(cfg.uncertainty, speed_range=(1.3, 2.0), rudder_scale=(0.8, 1.2))
    cfg = replace(cfg, uncertainty=replace(unc, disturbance_scale=(0.0, 1.25)))
    assert fit_basis(cfg) == "box", "auto: the engineering profile tunes on the box"
    fit = fit_to_vehicle(cfg)
    nominal = fit_to_vehicle(cfg, FitSettings(basis="nominal"))
    corner = slowest_plant(cfg)
    assert (corner.speed, corner.rudder_scale, corner.disturbance_scale) == (1.3, 0.8, 1.25)
    hold = holding(corner.model, cfg.disturbance, 1.25)
    turn = steady_turn(corner.model, 0.7 * (corner.model.delta_max - hold.peak))
    pre = fit.config.simulation.prefilter
    assert pre.limits == pytest.approx((turn.turn_rate, turn.turn_accel))
    assert pre.rate_max_deg_s < 0.8 * nominal.config.simulation.prefilter.rate_max_deg_s
    slowest = fit.config.simulation.available["setpoint4_fit"].duration
    assert slowest > nominal.config.simulation.available["setpoint4_fit"].duration
    assert fit.to_dict()["basis_plant"] == {
        "speed": 1.3, "rudder_scale": 0.8, "disturbance_scale": 1.25,
    }  # fmt: skip
    assert "the box's slowest plant (1.3 m/s, rudder x0.8, disturbance x1.25)" in fit.summary()
    # the slowest speed follows the fitted 90 deg step
    plant = replace(cfg.plant, speed=1.3)
    sim = toolbox.simulate(replace(fit.config, plant=plant), scenarios="setpoint4_fit")
    assert not sim.rows[0]["diverged"] and abs(sim.rows[0]["final_error_deg"]) < 0.5


def test_a_box_whose_slowest_plant_cannot_hold_is_refused_with_the_way_out(
    slow: tuple[Config, VehicleFit],
) -> None:
    cfg, _ = slow  # rudder x0.5 at 1 m/s under twice the disturbance: 100 deg and more
    keep = FitSettings(hold_share=1.0)
    with pytest.raises(InfeasibleError, match=r"on the box's slowest plant \(1 m/s, rudder x0.5"):
        fit_to_vehicle(cfg, keep)
    no_box = replace(cfg, robust=replace(cfg.robust, members=0))
    assert fit_basis(no_box) == "nominal" and fit_to_vehicle(no_box).basis is None


def test_the_disturbance_is_cut_to_what_the_slowest_plant_holds(
    slow: tuple[Config, VehicleFit],
) -> None:
    """The default ``hold_share = 0.8``: the top of the box's disturbance range comes
    down until holding on the slowest corner takes 80 % of its rudder, and says so."""
    cfg, _ = slow
    fit = fit_to_vehicle(cfg)
    corner = fit.basis
    assert corner is not None and (corner.speed, corner.rudder_scale) == (1.0, 0.5)
    lo, hi = fit.config.uncertainty.disturbance_scale
    assert lo == 0.0 and hi < 2.0 and hi == pytest.approx(2.0 * fit.disturbance_factor, rel=1e-12)
    held = holding(corner.model, fit.config.disturbance, hi)
    assert held.peak == pytest.approx(0.8 * corner.model.delta_max, rel=1e-12)
    assert fit.config.disturbance == cfg.disturbance, "the box's factor moves, not [disturbance]"
    assert f"disturbance_scale cut to [0, {hi:.3g}]" in fit.summary()
    assert fit.to_dict()["disturbance_factor"] == fit.disturbance_factor
    nominal = fit_to_vehicle(cfg, FitSettings(basis="nominal"))  # 12.2 deg held of 15
    f, d = nominal.disturbance_factor, nominal.config.disturbance
    assert f < 1.0 and d.bias == f * cfg.disturbance.bias
    assert d.amplitude == f * cfg.disturbance.amplitude
    assert nominal.holding.peak == pytest.approx(0.8 * math.radians(15.0), rel=1e-12)
    assert nominal.config.uncertainty == cfg.uncertainty, "the nominal basis leaves the box"
    roomy = fit_to_vehicle(cfg, FitSettings(hold_share=0.9))
    assert roomy.config.uncertainty.disturbance_scale[1] == pytest.approx(hi * 0.9 / 0.8)


def test_bad_fit_settings_are_one_line() -> None:
    with pytest.raises(toolbox.errors.ConfigError, match=r"simulation.fit.authority = 0.0"):
        FitSettings(authority=0.0)
    with pytest.raises(toolbox.errors.ConfigError, match=r"simulation.fit.hold_share = 1.5"):
        FitSettings(hold_share=1.5)
    with pytest.raises(toolbox.errors.ConfigError, match=r"simulation.fit.basis = 'worst'"):
        FitSettings(basis="worst")
    assert math.isinf(toolbox.Config().simulation.prefilter.rate_max_deg_s)


def weak_vehicle_file(
    tmp_path: Path, rudder: float = 0.4, speeds: tuple[float, float] = (1.0, 2.0)
) -> Path:
    """A vehicle file (as ``sosmc identify`` writes) of the stable Nomoto set with a
    weaker rudder."""
    from toolbox.identification.vehicle import VehicleModel
    from toolbox.plant.coefficients import load_coefficients

    c = load_coefficients("nomoto_stable")
    weak = replace(c, name="weak", Yuu_delta=rudder * c.Yuu_delta, Nuu_delta=rudder * c.Nuu_delta)
    vehicle = VehicleModel(
        weak, 0.1, math.inf, math.radians(15), speeds, servo_box={"T_delta": (0.09, 0.11)}
    )
    return vehicle.save(tmp_path / "weak.toml")


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    from toolbox.cli import main

    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_vehicle_fits_the_scenarios_and_says_so(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = weak_vehicle_file(tmp_path)
    logs = str(tmp_path / "logs")
    nominal = tmp_path / "nominal.toml"
    nominal.write_text('[simulation.fit]\nbasis = "nominal"\n')
    args = ("simulate", "--profile", "engineering", "--vehicle", str(path), "--no-plot")
    args += ("--config", str(nominal))
    code, out, err = run_cli(capsys, *args, "--scenario", "setpoint1_fit", "--logs", logs)
    assert code == 0, err
    assert err.startswith(f"scenarios fitted to {path}: the reference turns at most 0.6")
    assert "setpoint4_fit" in err and "setpoint1_fit" in out
    code, _, err = run_cli(capsys, *args, "--no-fit-scenarios", "--scenario", "setpoint1_fit")
    assert code == 2 and "unknown scenario 'setpoint1_fit'" in err


def test_tuning_infeasible_requirements_exits_3_and_creates_nothing(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    short = tmp_path / "short.toml"
    short.write_text(
        '[simulation]\nscenarios = ["quick90"]\n[[simulation.custom]]\nname = "quick90"\n'
        "duration = 15.0\ncommand_deg = 90.0\n"
    )
    logs = tmp_path / "logs"
    argv = ("tune", "--profile", "engineering", "--config", str(short), "--logs", str(logs))
    code, out, err = run_cli(capsys, *argv, "--budget", "80")
    assert code == 3 and out == "" and err.count("\n") == 1
    assert "requirements infeasible on the nominal plant" in err
    assert "final_max_abs_error_deg in quick90: a 90 deg turn takes at least" in err
    assert not logs.exists()


def test_tune_with_a_vehicle_tunes_and_records_the_fitted_problem(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    import json

    path = weak_vehicle_file(tmp_path, rudder=1.0, speeds=(1.3, 2.0))
    small = tmp_path / "small.toml"
    small.write_text(
        '[simulation]\nscenarios = ["setpoint2"]\n'
        "[uncertainty]\nrudder_scale = [0.8, 1.2]\ndisturbance_scale = [0.0, 1.25]\n"
        "[tuning]\nbudget = 4\npopulation = 2\n"
        "[robust]\nmembers = 2\nnoise_seeds = 2\nscreen_members = 0\nscreen_restarts = 1\n"
        "oos_members = 0\noos_noise_seeds = 0\n[certificate]\nafter_tune = false\n"
    )
    logs = tmp_path / "logs"
    argv = ("tune", "--profile", "engineering", "--config", str(small), "--vehicle", str(path))
    code, out, err = run_cli(capsys, *argv, "--logs", str(logs), "--json")
    assert code == 0, err
    assert err == "", "--json: no summary line on stderr"
    res = json.loads(out)
    assert res["scenarios"] == ["setpoint2_fit"]
    cfg = toolbox.load_config(Path(res["run_dir"]) / "config.toml")
    again = replace(cfg, simulation=replace(cfg.simulation, prefilter=replace(
        cfg.simulation.prefilter, rate_max_deg_s=math.inf, accel_max_deg_s2=math.inf)))  # fmt: skip
    fit = fit_to_vehicle(again)  # the recorded config is the fitted one: fitting it again
    assert cfg.simulation.prefilter.limits == pytest.approx(fit.config.simulation.prefilter.limits)
    assert fit.basis is not None and fit.basis.speed == 1.3, "the vehicle's slowest speed"
    assert cfg.simulation.available["setpoint2_fit"].duration > 30.0
    code, out, err = run_cli(capsys, *argv, "--logs", str(logs), "--no-fit-scenarios", "--json")
    assert code == 0, err
    assert json.loads(out)["scenarios"] == ["setpoint2"]
