"""The certificate: exact binomial statistics, its own seed stream, verdicts and reasons."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import binomtest
from test_cli import run_cli

from toolbox.certificate.draw import draw_plants, noise_seeds
from toolbox.certificate.run import certify, template_objective
from toolbox.certificate.settings import PLANTS_MAX, CertificateSettings
from toolbox.certificate.stats import (
    allowed_violations,
    minimum_plants,
    pass_probability,
    plants_for_power,
    violation_rate_upper,
)
from toolbox.config import Config, config_from_dict
from toolbox.errors import ConfigError
from toolbox.profiles import layer, load_profile
from toolbox.tuning.ensemble import HELD_OUT_STREAM, TUNING_STREAM, draw_members
from toolbox.tuning.rescore import score_plants
from toolbox.tuning.run import tune
from toolbox.tuning.scores import held_out_seeds, tuning_seeds

#: A cheap engineering problem: one short step, two tuning plants, a loose certificate
#: (epsilon 0.2 at 90 %: 11 plants).
CHEAP = {
    "simulation": {
        "scenarios": ["short"],
        "custom": [{"name": "short", "kind": "step", "duration": 12.0, "command_deg": 10.0}],
    },
    "metrics": {"steady_window": 4.0},
    "robust": {
        "members": 2,
        "noise_seeds": 2,
        "oos_members": 2,
        "oos_noise_seeds": 1,
        "screen_members": 0,
    },
    "certificate": {"epsilon": 0.2, "confidence": 0.9, "plants": 0},
}
GOOD = [0.33, 0.44, 1.96, 0.22]
#: A chattering design: the rudder rate breaks its limit on every plant.
BAD = [3.0, 5.0, 5.0, 5.0]


def cheap() -> Config:
    from toolbox.config_io import to_dict

    return config_from_dict(layer(to_dict(load_profile("engineering")), CHEAP), "cheap")


def test_clopper_pearson_matches_known_values_and_binomtest() -> None:
    # zero violations: 1 - (1 - c)^(1/N); the worked number
    assert violation_rate_upper(0, 90, 0.99) == pytest.approx(1 - 0.01 ** (1 / 90), rel=1e-12)
    assert round(violation_rate_upper(0, 90, 0.99), 4) == 0.0499
    assert violation_rate_upper(0, 89, 0.99) > 0.05 >= violation_rate_upper(0, 90, 0.99)
    assert violation_rate_upper(10, 10, 0.95) == 1.0
    for k, n, c in [(0, 20, 0.95), (3, 100, 0.99), (7, 300, 0.99), (49, 50, 0.9)]:
        # the one-sided bound at c is the upper end of the two-sided exact interval at 2c - 1
        ci = binomtest(k, n).proportion_ci(confidence_level=2 * c - 1, method="exact")
        assert violation_rate_upper(k, n, c) == pytest.approx(ci.high, rel=1e-9)
    with pytest.raises(ValueError):
        violation_rate_upper(5, 4, 0.99)


def test_sample_size_from_the_binomial() -> None:
    assert minimum_plants(0.05, 0.99) == 90
    assert minimum_plants(0.01, 0.95) == 299
    assert minimum_plants(0.2, 0.9) == 11
    for eps, c in [(0.05, 0.99), (0.1, 0.5), (0.001, 0.999)]:
        n = minimum_plants(eps, c)
        assert violation_rate_upper(0, n, c) <= eps < violation_rate_upper(0, n - 1, c)
    assert allowed_violations(90, 0.05, 0.99) == 0 and allowed_violations(89, 0.05, 0.99) == -1
    k = allowed_violations(300, 0.05, 0.99)
    assert violation_rate_upper(k, 300, 0.99) <= 0.05 < violation_rate_upper(k + 1, 300, 0.99)
    assert CertificateSettings().size == 90 and CertificateSettings(plants=120).size == 120


def test_sample_size_for_a_stable_verdict() -> None:
    """A design with violation probability p passes N plants with the binomial probability
    of at most the allowed count; the N that makes the verdict stable grows with p."""
    from scipy.stats import binom

    assert pass_probability(90, 0.0, 0.05, 0.99) == 1.0
    assert pass_probability(89, 0.0, 0.05, 0.99) == 0.0, "89 plants cannot certify"
    assert pass_probability(300, 0.01, 0.05, 0.99) == pytest.approx(binom.cdf(6, 300, 0.01))
    sizes = [plants_for_power(p, 0.05, 0.99, 0.999) for p in (0.0, 0.005, 0.01, 0.02)]
    assert sizes[0] == 90 and sizes == sorted(sizes) and sizes[-1] > 1000
    for n, p in zip(sizes, (0.0, 0.005, 0.01, 0.02), strict=True):
        assert pass_probability(n, p, 0.05, 0.99) >= 0.999
    assert plants_for_power(0.06, 0.05, 0.99, 0.999, limit=5000) == 0


@pytest.mark.parametrize(
    ("table", "culprit"),
    [
        ({"epsilon": 0.0}, "certificate.epsilon = 0.0"),
        ({"epsilon": 1.0}, "certificate.epsilon = 1.0"),
        ({"epsilon": -0.1}, "certificate.epsilon"),
        ({"epsilon": math.nan}, "certificate.epsilon = 'nan'"),
        ({"confidence": 1.0}, "certificate.confidence = 1.0"),
        ({"confidence": 0.0}, "certificate.confidence"),
        (
            {"plants": 10},
            "certificate.plants = 10 is out of range (allowed: 0 = the minimum, or 90",
        ),
        ({"plants": 10**9}, "certificate.plants = 1000000000"),
        ({"epsilon": 1e-9}, "needs"),
        ({"seed": -1}, "certificate.seed = -1"),
        ({"plant": 100}, "unknown key 'plant'"),
        ({"after_tune": 1}, "expected true or false"),
    ],
)
def test_bad_settings_are_one_line_errors(table: dict, culprit: str) -> None:
    with pytest.raises(ConfigError) as err:
        config_from_dict({"certificate": table}, "bad.toml")
    assert culprit in str(err.value) and "\n" not in str(err.value)


def test_the_certificate_stream_is_its_own() -> None:
    """No tuning or validation draw is a certificate draw, whatever the seeds."""
    cfg = replace(Config(), robust=replace(Config().robust, seed=5, members=4, noise_seeds=4))
    cert = draw_plants(cfg, "sosmc", 6, 5)
    assert cert == draw_plants(cfg, "sosmc", 9, 5)[:6], "adding plants never changes the others"
    assert cert != draw_plants(cfg, "sosmc", 6, 6)
    others = draw_members(cfg, "sosmc", 50, TUNING_STREAM) + draw_members(
        cfg, "sosmc", 50, HELD_OUT_STREAM
    )
    speeds = {c.model.speed for c in others}
    assert not speeds & {c.model.speed for c in cert}
    reserved = set(tuning_seeds(cfg)) | set(held_out_seeds(cfg))
    most = replace(cfg, robust=replace(cfg.robust, oos_noise_seeds=1000, noise_seeds=1000))
    reserved |= set(tuning_seeds(most)) | set(held_out_seeds(most))
    for seed in (0, 1, 123456):
        mine = noise_seeds(cfg, PLANTS_MAX, seed)
        assert len(set(mine)) == PLANTS_MAX and not reserved & set(mine)
    assert not set(noise_seeds(cfg, PLANTS_MAX, 0)) & set(noise_seeds(cfg, PLANTS_MAX, 1))


def test_chunks_do_not_change_the_scores() -> None:
    cfg = cheap()
    tmpl = template_objective(cfg, "sosmc")
    cases = draw_plants(cfg, "sosmc", 5, 0)
    seeds = noise_seeds(cfg, 5, 0)
    g = np.array([GOOD])
    a = score_plants(tmpl, cfg, g, cases, seeds, chunk=2)
    b = score_plants(tmpl, cfg, g, cases, seeds)
    assert np.array_equal(a.costs, b.costs)
    assert all(
        np.array_equal(x[k], y[k], equal_nan=True)
        for x, y in zip(a.metrics, b.metrics, strict=True)
        for k in x
    )


def test_a_bad_design_is_not_deployable_with_its_reasons() -> None:
    cert = certify(cheap(), BAD)
    rep = cert.to_dict()
    assert rep["plants"] == 11 and rep["cases"] == 11 and rep["violations"] == 11
    assert rep["violation_rate_upper"] == 1.0 and not rep["deployable"] and not rep["certified"]
    rate = next(r for r in rep["requirements"] if r["name"] == "rudder_rate_rms_deg_s")
    assert rate["violations"] == 11 and rate["worst"] > 10 and rate["where"]["plant"] in range(11)
    assert any(r.startswith("certificate: 11 of 11 fresh plants") for r in rep["reasons"])
    assert any("RMS rudder rate" in r and "11 of 11 plants" in r for r in rep["reasons"])
    assert any(r.startswith("nominal plant: RMS rudder rate") for r in rep["reasons"])
    frame = cert.to_frame()
    assert (
        len(frame) == 11 and frame["violates"].all() and (frame["rudder_rate_rms_deg_s"] > 10).all()
    )


def test_certify_and_tune_agree_on_the_same_design_and_seed() -> None:
    cfg = cheap()
    res = tune(cfg, budget=40, population=10, seed=1)
    assert res.certificate is not None
    again = certify(cfg, res.best, seed=cfg.certificate.seed).to_dict()
    mine = res.to_dict()["certificate"]
    for key in ("elapsed_s",):
        mine.pop(key), again.pop(key)
    for key in ("controller", "gains"):
        again.pop(key)
    assert mine == again
    verdict = res.to_dict()
    assert verdict["deployable"] == (res.nominal["deployable"] and mine["certified"])
    other = certify(cfg, res.best, seed=7)
    assert other.settings.seed == 7 and other.plants != res.certificate.plants


@pytest.mark.parametrize(
    ("argv", "culprit"),
    [
        (["--plants", "5"], "--plants 5: certificate.plants = 5"),
        (["--plants", "1000000"], "--plants 1000000"),
        (["--seed", "-2"], "--seed -2: certificate.seed = -2"),
        (["--gains", "1,2"], "--gains"),
        (["--backend", "gpu"], "backend 'gpu'"),
    ],
)
def test_certify_refuses_bad_input_with_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], culprit: str
) -> None:
    base = ["certify", "--profile", "engineering", "--gains", ",".join(map(str, GOOD))]
    logs = tmp_path / "logs"
    code, _, err = run_cli(capsys, *base, *argv, "--logs", str(logs))
    assert code == 2 and culprit in err and len(err.strip().splitlines()) == 1
    assert not logs.exists(), "checks come before any file"


def test_certify_command_records_a_run(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from toolbox.config_io import dumps_toml

    cfg = tmp_path / "cheap.toml"
    cfg.write_text(dumps_toml(CHEAP))
    gains = ",".join(map(str, BAD))
    argv = ["certify", "--profile", "engineering", "--config", str(cfg), "--gains", gains]
    code, out, _ = run_cli(capsys, *argv, "--plants", "12", "--json", "--logs", str(tmp_path))
    assert code == 0
    rep = json.loads(out)
    assert rep["plants"] == 12 and not rep["deployable"] and Path(rep["mcap"]).is_file()
    from toolbox.recording.query import load_topic

    frame = load_topic(tmp_path, "/certificate/plants")
    assert len(frame) == 12 and frame["violates"].all()
    code, out, _ = run_cli(capsys, *argv, "--no-record", "--logs", str(tmp_path / "none"))
    assert code == 0 and "NOT deployable" in out and not (tmp_path / "none").exists()


def test_screened_restarts_keep_the_budget_and_the_best_held_winner() -> None:
    """Screened restarts: the budget split over restarts, each winner checked on further
    tuning plants, the one violating fewest kept; exact budget, deterministic."""
    cfg = cheap()
    cfg = replace(cfg, robust=replace(cfg.robust, screen_members=6, screen_restarts=3))
    a = tune(cfg, budget=61, population=10, seed=0, certify=False)
    b = tune(cfg, budget=61, population=10, seed=0, certify=False)
    assert a.result.n_evaluations == 61 and np.array_equal(a.best_gains, b.best_gains)
    screen = a.in_sample["screen"]
    assert screen["pool"] == 6 and [r["budget"] for r in screen["log"]] == [21, 20, 20]
    rank = [(r["member_violators"] + r["pool_violators"], r["cost"]) for r in screen["log"]]
    assert rank[screen["kept"]] == min(rank)
    assert a.cost == screen["log"][screen["kept"]]["cost"]
    assert a.in_sample["members"] == 2 and len(a.in_sample["member_costs"]) == 2
    fes = a.history()["fes"]
    assert fes == sorted(fes) and fes[-1] == 61
    with pytest.raises(ConfigError, match=r"too small for robust\.screen_restarts"):
        tune(cfg, budget=25, population=10, certify=False)
