"""Identification where the truth is known, the model family written once, vehicle files."""

from __future__ import annotations

import math
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from toolbox.errors import ConfigError
from toolbox.identification.compare import compare_model
from toolbox.identification.data import prepare
from toolbox.identification.family import (
    MassProperties,
    normalised_from_coefficients,
    normalised_plant,
    to_coefficients,
)
from toolbox.identification.fit import linearised_step
from toolbox.identification.identify import identify
from toolbox.identification.result import IdentificationResult
from toolbox.identification.settings import IdentificationSettings
from toolbox.identification.vehicle import VehicleModel, apply_vehicle, load_vehicle
from toolbox.plant.coefficients import Coefficients, ExtendedCoefficients, load_coefficients
from toolbox.plant.model import SwayYawModel, rhs
from toolbox.plant.parameters import PlantParameters
from toolbox.trials.manoeuvres import Manoeuvre, run_manoeuvre
from toolbox.trials.record import noise_rng
from toolbox.trials.trial import Trial

REMUS = load_coefficients("remus100")
#: The plant of the truth-known checks: the toolbox's open-loop stable set. (On the
#: unstable REMUS 100 the whole-trial output-error fit can end in another minimum;
#: docs/identification.md, section 6.)
STABLE = load_coefficients("nomoto_stable")


def truth_trials(
    seed: int,
    specs: tuple[tuple[str, float, float, float], ...],
    coefficients: Coefficients | None = None,
) -> list[Trial]:
    """Noisy manoeuvres (of the stable set unless given) simulated at the log rate
    (``hold = start`` is exact)."""
    out = []
    for i, (kind, a, speed, duration) in enumerate(specs):
        m = Manoeuvre(kind, rudder_deg=a, heading_change_deg=a, duration_s=duration)
        run = run_manoeuvre(m, SwayYawModel(coefficients or STABLE, speed=speed), dt=0.02)
        meas = run.measured(noise_rng(seed, f"{m.name}-{i}"))
        frame = pd.DataFrame({"t": run.columns["t"], **meas, "delta_cmd": run.columns["delta_cmd"]})
        out.append(Trial(f"{m.name}@{speed}", frame, {}))
    return out


#: Wald intervals where a test checks the estimates, not the intervals (about 7 times
#: faster than the default profile-likelihood ones).
TRUTH_SETTINGS = IdentificationSettings(
    structures=("prestero",), hold="start", rate_limit="off", speed_window=math.inf,
    intervals="wald",
)  # fmt: skip
PROFILE_SETTINGS = replace(TRUTH_SETTINGS, intervals="profile")
TRUTH = normalised_from_coefficients(STABLE) | {"T_delta": 0.1}


def coverage(seeds: range, specs: tuple[tuple[str, float, float, float], ...]) -> float:
    hits = []
    for seed in seeds:
        est = identify(truth_trials(seed, specs), PROFILE_SETTINGS).estimates
        hits += [est.interval(n)[0] <= TRUTH[n] <= est.interval(n)[1] for n in est.names]
    return float(np.mean(hits))


SHORT = (("zigzag", 20.0, 1.0, 40.0), ("zigzag", 20.0, 2.0, 40.0), ("turn", 15.0, 1.5, 30.0))
FULL = (
    ("zigzag", 20.0, 1.0, 40.0), ("zigzag", 20.0, 1.5, 40.0), ("zigzag", 20.0, 2.0, 40.0),
    ("turn", 15.0, 1.5, 30.0),
)  # fmt: skip


@pytest.fixture(scope="module")
def truth_result() -> IdentificationResult:
    """The stable set identified from three short noisy manoeuvres (seed 0)."""
    return identify(truth_trials(0, SHORT), TRUTH_SETTINGS)


def test_identify_recovers_a_toolbox_plant(truth_result: IdentificationResult) -> None:
    res = truth_result
    est = res.estimates
    z = [abs(v - TRUTH[n]) / s for n, v, s in zip(est.names, est.values, est.sd, strict=True)]
    assert max(z) < 4.5, dict(zip(est.names, z, strict=True))
    assert np.mean(np.array(z) < 1.96) >= 0.7
    assert set(res.residuals[res.trials[0]["name"]]) == {"v", "r", "delta"}
    assert (not res.servo.identified and "not" in res.servo.why) or res.settings.rate_limit == "off"


def oracle_coverage(seed: int, specs: tuple[tuple[str, float, float, float], ...]) -> float:
    """Share of a perfect interval's hits on the draws of ``seed``: the linearised
    estimate's error from the truth (true speeds, true sigmas) within 1.96 sd."""
    sigma = np.array([0.01, math.radians(0.05), math.radians(0.1), math.radians(0.05)])
    data = []
    for (_, _, speed, _), trial in zip(specs, truth_trials(seed, specs), strict=True):
        frame = trial.frame.copy()
        frame["u"] = speed
        data.append(prepare(Trial(trial.name, frame, {}), math.radians(15), "start", math.inf))
    free = [n for n in TRUTH if n[1:] in ("Uv", "Ur", "vv", "rr", "Ud") or n == "T_delta"]
    x0 = np.zeros((len(data), 4))  # the manoeuvres start from straight running, heading 0
    _, step, sd = linearised_step(
        data, free, TRUTH | {"rate_max": 1e6}, sigma, TRUTH_SETTINGS.fitted, x0
    )
    return float(np.mean(np.abs(step / sd) <= 1.96))


def test_profile_intervals_follow_the_cost_where_it_is_not_quadratic() -> None:
    """One short zig-zag fitted with a structure that lacks the plant's cross-flow terms
    (about 2 s): the servo's cost is quadratic, so its profile interval is the Wald one;
    the hull terms' are not, and their profile intervals are lopsided."""
    res = identify(truth_trials(0, SHORT[:1]), replace(PROFILE_SETTINGS, structures=("linear",)))
    est = res.estimates
    assert est.method == "profile" and res.timings["interval_refits"] >= 2 * len(est.names)
    np.testing.assert_allclose(est.interval("T_delta"), est.wald_interval("T_delta"), rtol=1e-3)
    ratios = []
    for i, n in enumerate(est.names):
        (lo, hi), w_hi = est.interval(n), est.wald_interval(n)[1]
        assert lo < est.values[i] < hi
        ratios.append((hi - est.values[i]) / (w_hi - est.values[i]))
    assert max(ratios) > 1.2 and min(ratios) < 0.85, ratios
    row = res.to_dict()["estimates"]["parameters"]["yUv"]
    assert row["interval"] != row["wald_interval"]


@pytest.mark.slow
def test_profile_intervals_cover_where_the_linearisation_does_not() -> None:
    """Seed 6 of the four short trials: four of the sway terms' Wald intervals miss the
    truth (``yUv`` 3.0 sd away where the linearised problem puts it 1.6 sd away: the cost
    is far from quadratic there); the profile-likelihood intervals follow the cost and
    miss only two of them."""
    est = identify(truth_trials(6, FULL), PROFILE_SETTINGS).estimates
    assert est.method == "profile"
    wald = [
        n for n in est.names if not est.wald_interval(n)[0] <= TRUTH[n] <= est.wald_interval(n)[1]
    ]
    profile = [n for n in est.names if not est.interval(n)[0] <= TRUTH[n] <= est.interval(n)[1]]
    assert len(wald) >= 4 and {"yUv", "yUr"} <= set(wald), wald
    assert set(profile) < set(wald), (profile, wald)
    for n, v in zip(est.names, est.values, strict=True):
        lo, hi = est.interval(n)
        assert lo < v < hi


@pytest.mark.slow
def test_the_profile_search_restarts_a_fit_stuck_in_a_local_minimum() -> None:
    """The open-loop unstable REMUS 100, seed 1 of the four short trials (about 15 s): the
    fit alone ends in another minimum (``nUr``'s sign wrong); a profile refit finds a lower
    cost, the fit restarts from it and ends near the truth."""
    trials = truth_trials(1, FULL, REMUS)
    truth = normalised_from_coefficients(REMUS) | {"T_delta": 0.1}
    stuck = identify(trials, TRUTH_SETTINGS)
    assert stuck.values["nUr"] * truth["nUr"] < 0, "the Wald-only fit is in the other minimum"
    res = identify(trials, PROFILE_SETTINGS)
    assert res.timings["interval_restarts"] >= 1 and res.cost < stuck.cost
    est = res.estimates
    z = [abs(v - truth[n]) / sd for n, v, sd in zip(est.names, est.values, est.sd, strict=True)]
    assert max(z) < 4.0, dict(zip(est.names, z, strict=True))


@pytest.mark.slow
def test_intervals_cover_the_truth_over_noise_seeds() -> None:
    """Five seeds (about 45 s of CPU): the profile intervals cover the truth nearly as often as a
    perfect interval does on the same noise draws (a few seeds' coverage is mostly luck:
    seed 3 alone puts ``nUr`` 4.1 sd from the truth in the linearised problem), and in at
    least 85 % of the cases. ``experiments/identification_report.py coverage`` runs ten
    and more (docs/identification.md, section 6)."""
    seeds = range(5)
    got = coverage(seeds, FULL)
    perfect = float(np.mean([oracle_coverage(seed, FULL) for seed in seeds]))
    assert got >= 0.85 and got >= perfect - 0.05, (got, perfect)


def test_normalised_form_is_the_toolbox_model() -> None:
    """The mass-normalised plant and its dimensional coefficients give the same rhs."""
    theta = normalised_from_coefficients(REMUS) | {"T_delta": 0.1}
    coef = to_coefficients(theta, MassProperties(), "x", "")
    x = (np.array([0.1, -0.2]), np.array([0.05, 0.3]), np.zeros(2), np.array([0.1, -0.2]))
    a = rhs(SwayYawModel(REMUS, speed=1.7), x, np.array([0.2, -0.1]), 0.0)
    b = rhs(normalised_plant(theta, 1.7, math.radians(15), None), x, np.array([0.2, -0.1]), 0.0)
    c = rhs(SwayYawModel(coef, speed=1.7), x, np.array([0.2, -0.1]), 0.0)
    for ai, bi, ci in zip(a, b, c, strict=True):
        assert np.allclose(ai, bi, rtol=1e-12, atol=1e-15)
        assert np.allclose(ai, ci, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("name", ["remus100", "nomoto_stable"])
def test_built_in_sets_keep_their_parameters_bit_for_bit(name: str) -> None:
    """hull_products forms the products as the model always did; no extended term appears."""
    c, U = load_coefficients(name), 1.37
    p = SwayYawModel(c, speed=U).parameters
    assert (p.Yuv_U, p.Yur_m_U, p.Nuv_U, p.Nur_U) == (
        c.Yuv * U, (c.Yur - c.m) * U, c.Nuv * U, c.Nur * U,
    )  # fmt: skip
    assert (p.Yuu_delta_U2, p.Nuu_delta_U2) == (c.Yuu_delta * U**2, c.Nuu_delta * U**2)
    assert p.Yvr is p.Nvr is p.Yrv is p.Nrv is None
    zero = ExtendedCoefficients(**asdict(c))
    assert SwayYawModel(zero, speed=U).parameters == p


def test_extended_terms_enter_the_equations() -> None:
    ext = ExtendedCoefficients(**asdict(REMUS) | {"Yv": -5.0, "Nr": -1.0, "Nvr": -20.0})
    p = SwayYawModel(ext, speed=1.5).parameters
    base = SwayYawModel(REMUS, speed=1.5).parameters
    assert p.Yuv_U == base.Yuv_U + -5.0 and p.Nur_U == base.Nur_U + -1.0
    assert p.Nvr == -20.0 and p.Yvr == 0.0 and p.Yrv is None
    v, r = 0.2, 0.1
    Y, N = p.hull_forces(v, r, 0.0, 0.0)
    Y0, N0 = base.hull_forces(v, r, 0.0, 0.0)
    assert math.isclose(Y - Y0, -5.0 * v, rel_tol=1e-12)
    assert math.isclose(N - N0, -1.0 * r - 20.0 * abs(v) * r, rel_tol=1e-12)


def test_compiled_kernel_runs_an_extended_plant_like_numpy() -> None:
    from toolbox.config import Config
    from toolbox.sim.compiled import PlantCase, compiled_available, evaluate
    from toolbox.sim.setup import build_closed_loop

    loop = build_closed_loop(Config())
    if not compiled_available(loop):
        pytest.skip("no C compiler")
    ext = ExtendedCoefficients(**asdict(REMUS) | {"Nvr": -30.0, "Yrv": 5.0, "Nr": -0.5})
    cases = [PlantCase(replace(loop.model, coefficients=ext))]
    gains = loop.default_gains[None, :]
    native = evaluate(loop, gains, backend="compiled", plants=cases)
    reference = evaluate(loop, gains, backend="numpy", plants=cases)
    plain = evaluate(loop, gains, backend="compiled")
    for a, b, c in zip(native, reference, plain, strict=True):
        assert np.allclose(a.final_state, b.final_state, rtol=1e-9, atol=1e-12)
        assert not np.allclose(a.final_state, c.final_state)


def test_vehicle_file_round_trip_and_apply(
    tmp_path: Path, truth_result: IdentificationResult
) -> None:
    res = truth_result
    path = res.vehicle("truth").save(tmp_path / "v.toml")
    with pytest.raises(ConfigError, match="exists"):
        res.vehicle().save(path)
    v = load_vehicle(path)
    assert v.structure == "prestero" and v.coefficients.name == "truth"
    assert math.isclose(v.rudder_time_constant, res.values["T_delta"])
    assert v.coefficient_box["Nuv"][0] <= v.coefficients.Nuv <= v.coefficient_box["Nuv"][1]
    assert load_coefficients(str(path)) == v.coefficients
    from toolbox.config import Config

    cfg = apply_vehicle(Config(), v)
    assert cfg.plant.coefficients == str(path) and cfg.uncertainty.speed_range == v.speed_range
    with pytest.raises(ConfigError, match="outside the speed range"):
        apply_vehicle(replace(Config(), plant=replace(Config().plant, speed=3.0)), v)
    box = cfg.uncertainty.box
    assert set(v.coefficient_box) <= set(box) and box["Yvdot"] == (STABLE.Yvdot,) * 2
    assert cfg.uncertainty.rudder_scale[0] < 1.0 < cfg.uncertainty.rudder_scale[1]
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("rudder_max_deg", "rudder_mx_deg"))
    with pytest.raises(ConfigError, match="servo: unknown key 'rudder_mx_deg'"):
        load_vehicle(bad)


def test_tuning_draws_plants_from_an_identified_box(tmp_path: Path) -> None:
    """--vehicle: the ensemble's plants lie in the vehicle's box, the wider family's
    terms (Nv, Nvr, ...) included; without a box the draws are those of before."""
    from toolbox.config import Config
    from toolbox.plant.uncertainty import PlantUncertainty
    from toolbox.tuning.ensemble import TUNING_STREAM, draw_members

    theta = normalised_from_coefficients(REMUS) | {"T_delta": 0.1, "nv": -0.05, "nvr": -2.0}
    coef = to_coefficients(theta, MassProperties(), "boxed", "")
    box = {n: tuple(sorted((0.9 * getattr(coef, n), 1.1 * getattr(coef, n))))
           for n in ("Yuv", "Nuv", "Nur", "Nv", "Nvr", "Nuu_delta")}  # fmt: skip
    v = VehicleModel(coef, 0.1, math.inf, math.radians(15), (1.0, 2.0), coefficient_box=box)
    path = v.save(tmp_path / "v.toml")
    cfg = apply_vehicle(Config(), load_vehicle(path))
    members = draw_members(cfg, "sosmc", 16, TUNING_STREAM)
    for name, (lo, hi) in box.items():
        drawn = [getattr(m.model.coefficients, name) for m in members]
        assert all(lo <= x <= hi for x in drawn), name
        assert max(drawn) - min(drawn) > 0.5 * (hi - lo), name  # spread over the box
    assert all(m.model.coefficients.Yvdot == coef.Yvdot for m in members)  # held
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    plain = PlantUncertainty().draw(REMUS, rng_a)
    boxed = PlantUncertainty(coefficient_box=(("Nuv", -1.0, -0.5),)).draw(REMUS, rng_b)
    assert -1.0 <= boxed.coefficients.Nuv <= -0.5
    assert replace(boxed.coefficients, Nuv=plain.coefficients.Nuv) == plain.coefficients
    with pytest.raises(ConfigError, match="coefficient_box"):
        PlantUncertainty(coefficient_box=(("Nuv", -0.5, -1.0),))


def test_compare_model_with_the_true_plant_fits_to_the_noise() -> None:
    """Exact on noise-free trials; on noisy ones of a stable plant, errors near the noise.

    (REMUS 100 is open-loop unstable: from a noisy first state its replay drifts
    onto another trajectory within seconds, so the noisy check uses the stable set.)
    """
    stable = load_coefficients("nomoto_stable")
    for coef, noisy in ((REMUS, False), (stable, True)):
        vehicle = VehicleModel(coef, 0.1, math.inf, math.radians(15), (0.9, 2.1))
        trials = []
        for kind in ("zigzag", "turn"):
            run = run_manoeuvre(Manoeuvre(kind, duration_s=30.0), SwayYawModel(coef), dt=0.02)
            cols = dict(run.columns)
            if noisy:
                cols |= run.measured(noise_rng(4, kind))
            trials.append(Trial(kind, pd.DataFrame(cols), {}))
        for fits in compare_model(vehicle, trials, hold="start").fits.values():
            if noisy:
                assert fits["r"]["fit_percent"] > 97.0
                assert fits["r"]["rms"] < 3.0 * math.radians(0.05)
            else:
                assert fits["r"]["fit_percent"] > 99.999 and fits["psi"]["rms"] < 1e-9


def test_structure_selection_prefers_the_true_family_member() -> None:
    s = replace(TRUTH_SETTINGS, structures=("linear", "prestero"), folds=2, horizons=(4.0,))
    res = identify(truth_trials(3, SHORT[:2]), s)
    assert res.structure.name == "prestero"
    costs = {c.structure.name: c.cost for c in res.candidates}
    assert costs["prestero"] < costs["linear"]


def test_settings_are_strict(tmp_path: Path) -> None:
    from toolbox.identification.settings import load_identification_settings

    f = tmp_path / "s.toml"
    f.write_text('structures = ["prestero", "bogus"]\n')
    with pytest.raises(ConfigError, match="structures"):
        load_identification_settings(str(f))
    f.write_text("foldz = 3\n")
    with pytest.raises(ConfigError, match="unknown key 'foldz'"):
        load_identification_settings(str(f))
    f.write_text("[mass]\nm = -1.0\n")
    with pytest.raises(ConfigError, match=r"m = -1\.0"):
        load_identification_settings(str(f))


def test_plant_parameters_absent_couplings_not_in_kernel_structure() -> None:
    from toolbox.sim.compiled.plants import PlantStructure

    assert PlantStructure.of(SwayYawModel(REMUS)).couplings == ()
    ext = ExtendedCoefficients(**asdict(REMUS) | {"Nvr": -3.0})
    assert PlantStructure.of(SwayYawModel(ext)).couplings == ("Yvr",)
    assert isinstance(SwayYawModel(ext).parameters, PlantParameters)


@pytest.mark.slow
def test_shared_trials_acceptance() -> None:
    """Identify on the zig-zags and turning circles; yaw-rate fit >= 85 % on the others."""
    import os

    default = Path(__file__).resolve().parents[2] / "shared/data/trials"
    SHARED = Path(os.environ.get("SOSMC_TRIALS_DIR", default))
    if not SHARED.is_dir():
        pytest.skip("shared trials not present")
    from toolbox.trials import load_trials

    names = sorted(p.name for p in SHARED.iterdir() if p.is_dir())
    fit = [SHARED / n for n in names if "zigzag" in n or "turn" in n]
    test = [SHARED / n for n in names if not ("zigzag" in n or "turn" in n)]
    res = identify(load_trials(fit), IdentificationSettings(intervals="wald"))  # the fits
    vehicle = VehicleModel(
        to_coefficients(res.values, MassProperties(), "shared", ""), res.values["T_delta"],
        res.servo.rate_max, res.delta_max, res.speed_range,
    )  # fmt: skip
    cmp = compare_model(vehicle, load_trials(test))
    for name, fits in cmp.fits.items():
        assert fits["r"]["fit_percent"] >= 85.0, (name, fits)
