"""Every law on equal terms (``sosmc compare-laws``) and the design report's markdown."""

from __future__ import annotations

import importlib.util
import json
import math
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from toolbox.cli import main
from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.compare_laws import IN_SAMPLE_BASIS, LAWS, compare_laws, margins
from toolbox.tuning.run import tune

ROOT = Path(__file__).resolve().parents[1]
ONE = Config(simulation=SimulationSettings(scenarios=("setpoint1",)))
TINY = replace(ONE, robust=replace(ONE.robust, oos_noise_seeds=1, oos_members=0))
SETTINGS = {"optimizer": "sar", "budget": 40, "population": 10, "seed": 3}
ROW_KEYS = {
    "controller",
    "gains",
    "cost",
    "rmse_deg",
    "default_cost",
    "oos_mean",
    "oos_worst",
    "in_sample",
    "out_of_sample",
    "rudder_rate_rms_deg_s",
    "rudder_travel_deg",
    "needs",
    "deployable",
    "deployable_reasons",
    "certificate",
    "deployable_basis",
}
MARGIN_KEYS = {"min_margin", "binding", "deployable", "reasons"}


def test_compare_laws_tunes_every_law_alike() -> None:
    cmp = compare_laws(TINY, **SETTINGS)
    assert [r.controller for r in cmp.rows] == list(LAWS)
    for res in cmp.results:
        assert (res.optimizer, res.budget, res.population, res.seed) == ("sar", 40, 10, 3)
        assert res.space == "full" and res.result.n_evaluations <= 40
    rep = cmp.to_dict()
    assert {rep[k] for k in ("optimizer", "space")} == {"sar", "full"}
    for row, res in zip(rep["rows"], cmp.results, strict=True):
        assert set(row) == ROW_KEYS
        assert set(row["in_sample"]) == set(row["out_of_sample"]) == MARGIN_KEYS
        assert row["cost"] == res.cost and row["gains"] == res.best
        assert row["oos_mean"] == res.out_of_sample["mean"]
        assert row["in_sample"]["deployable"] == res.to_dict()["deployable"]
        # The verdict is the tuning result's own, reasons and certificate included.
        own = res.to_dict()
        assert row["deployable"] == own["deployable"]
        assert list(row["deployable_reasons"]) == list(own["deployable_reasons"])
        assert row["certificate"] == own.get("certificate")
        assert row["deployable_basis"] == own.get("deployable_basis", IN_SAMPLE_BASIS)
        assert row["needs"]["gains"] == list(res.loop.law.gain_names)
        assert row["rudder_rate_rms_deg_s"] > 0 and row["rudder_travel_deg"] > 0
    json.dumps(rep, allow_nan=True)
    # The same as one plain tune() of that law: nothing in the comparison favours a law.
    alone = tune(TINY, "pid", space="full", **SETTINGS)
    assert alone.cost == cmp.rows[2].cost


def test_margins_are_relative_and_name_the_binding_requirement() -> None:
    block = {
        "requirements": [
            {"name": "a", "value": 4.0, "limit": 5.0, "margin": 1.0, "met": True},
            {"name": "b", "value": 12.0, "limit": 10.0, "margin": -2.0, "met": False},
            {"name": "off", "value": 99.0, "limit": math.inf, "margin": math.inf, "met": True},
            {"name": "na", "value": math.nan, "limit": 1.0, "margin": math.nan, "met": True},
        ],
        "deployable": False,
        "deployable_reasons": ["b is 12 > 10"],
    }
    m = margins(block)
    assert m.binding == "b" and m.min_margin == pytest.approx(-0.2)
    assert not m.deployable and m.reasons == ("b is 12 > 10",)


def test_compare_laws_rejects_an_unknown_law() -> None:
    with pytest.raises(ConfigError, match="compare-laws"):
        compare_laws(TINY, laws=("sosmc", "lqr"))


def test_compare_laws_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg = tmp_path / "one.toml"
    cfg.write_text(
        '[simulation]\nscenarios = ["setpoint1"]\n[robust]\noos_noise_seeds = 1\noos_members = 0\n'
    )
    argv = ["compare-laws", "--config", str(cfg), "--budget", "20", "--population", "10"]
    assert main([*argv, "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert [r["controller"] for r in rep["rows"]] == list(LAWS)
    assert (rep["budget"], rep["seed"]) == (20, 0)
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert all(f"\n{law:>5}  " in text for law in LAWS) and "min margin" in text
    assert "\npid needs: measured psi, r; reference psi_d, psi_d_dot; no model" in text
    assert "\nfosmc needs: measured psi, r, beta; reference psi_d, psi_d_dot, psi_d_ddot" in text
    # tune certifies every design (the paper profile's box, 90 plants): the basis says so
    assert "NOT deployable (nominal plant and certificate (90 fresh plants, seed 0" in text


# ------------------------------------------------------------------ design report


def design_report() -> ModuleType:
    """experiments/design_report.py as a module (experiments/ is not a package)."""
    spec = importlib.util.spec_from_file_location(
        "design_report", ROOT / "experiments/design_report.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _req(value: float, limit: float = 2.0) -> dict[str, Any]:
    return {
        "name": "final_rudder_p2p_deg",
        "value": value,
        "limit": limit,
        "margin": limit - value,
        "met": value <= limit,
    }


def _block(value: float) -> dict[str, Any]:
    ok = value <= 2.0
    rate = {
        "name": "rudder_rate_rms_deg_s",
        "value": 3.0,
        "limit": 10.0,
        "margin": 7.0,
        "met": True,
    }
    reasons = [] if ok else [f"rudder peak-to-peak in the last 10 s is {value} deg > 2 deg"]
    return {"requirements": [_req(value), rate], "deployable": ok, "deployable_reasons": reasons}


def fake_data(out_values: dict[str, float]) -> dict[str, Any]:
    """What collect() returns, for laws whose held-out rudder p2p is ``out_values``."""
    tunes, rows = {}, []
    for i, (law, v) in enumerate(out_values.items()):
        oos = {
            "mean": 10.0 + i,
            "worst": 11.0 + i,
            "cvar": 10.5 + i,
            "diverged_share": 0.0,
            "cost": 10.0 + i,
            "default": {"mean": 12.0, "cost": 12.0},
            **_block(v),
        }
        tunes[law] = {
            "cost": 9.0 + i,
            "requirements": _block(1.0)["requirements"],
            "in_sample": _block(1.0),
            "out_of_sample": oos,
        }
        rel = (2.0 - v) / 2.0
        rows.append(
            {
                "controller": law,
                "gains": {"k": 1.0},
                "cost": 9.0 + i,
                "rmse_deg": 9.0 + i,
                "default_cost": 12.0,
                "oos_mean": 10.0 + i,
                "oos_worst": 11.0 + i,
                "rudder_rate_rms_deg_s": 3.0,
                "rudder_travel_deg": 50.0,
                "in_sample": {
                    "min_margin": 0.5,
                    "binding": "final_rudder_p2p_deg",
                    "deployable": True,
                    "reasons": [],
                },
                "out_of_sample": {
                    "min_margin": rel,
                    "binding": "final_rudder_p2p_deg",
                    "deployable": v <= 2.0,
                    "reasons": [],
                },
                "needs": {
                    "gains": ["k"],
                    "measured": ["psi", "r"],
                    "reference": ["psi_d", "psi_d_dot"],
                    "model": [],
                    "settings": {"schedule": "none"},
                },
                "deployable": v <= 2.0,
                "deployable_reasons": [] if v <= 2.0 else [f"p2p is {v} deg > 2 deg"],
                "certificate": None,
                "deployable_basis": "requirements on every tuning plant; no certificate",
            }
        )
    paper = {
        "optimizer": "sar",
        "cost": 12.0,
        "default_cost": 12.5,
        **_block(19.7),
        "out_of_sample": {"cost": 12.1, "default": {"cost": 12.4}},
    }
    profile = {
        "coefficients": "remus100",
        "speed": 1.5,
        "rudder_max_deg": 15.0,
        "rudder_rate_max_deg_s": 20.0,
        "scenarios": ["setpoint1"],
        "members": 8,
        "aggregate": "mean",
        "oos_noise_seeds": 4,
        "oos_members": 8,
    }
    comparison = {
        "optimizer": "sar",
        "space": "full",
        "budget": 400,
        "population": 20,
        "seed": 0,
        "requirements_mode": "enforce",
        "rows": rows,
    }
    return {
        "profile": profile,
        "comparison": comparison,
        "tunes": tunes,
        "paper": paper,
        "figures": {law: f"figures/design_{law}.png" for law in out_values},
        "pareto": None,
        "pareto_note": "not traced: no pareto here.",
        "elapsed_s": 1.0,
    }


def test_design_markdown_from_a_fake_result() -> None:
    dr = design_report()
    text = dr.build_markdown(fake_data({"sosmc": 1.5, "fosmc": 3.0, "pid": 1.0}))
    for n in range(1, 8):
        assert f"\n## {n}. " in text
    assert "![PID](figures/design_pid.png)" in text
    assert "| final_rudder_p2p_deg | 2 | 1 | 1 | yes | 3 | -1 | **no** |" in text
    assert "not traced: no pareto here." in text
    # Paper: 4 % lower J, not deployable; engineering: the deployable law of lowest held-out J.
    assert "by 4 % against the default gains" in text and "not deployable" in text
    assert "super-twisting SMC, PID are, and the best of them is super-twisting SMC" in text
    assert "| PID | k | psi, r | psi_d, psi_d_dot | none | schedule = none |" in text
    assert "- first-order SMC: not deployable: p2p is 3.0 deg > 2 deg." in text
    assert "verdict (requirements on every tuning plant; no certificate)" in text


def test_design_verdict_without_a_deployable_law_names_the_least_violated() -> None:
    dr = design_report()
    text = dr.build_markdown(fake_data({"sosmc": 5.0, "fosmc": 3.0, "pid": 4.0}))
    assert "no law is in this run; the closest is first-order SMC" in text
    alone = dr.build_markdown(fake_data({"sosmc": 1.0, "fosmc": 3.0, "pid": 4.0}))
    assert "only one law is, and it is super-twisting SMC" in alone


def test_design_markdown_shows_the_certified_verdict_when_the_results_carry_one() -> None:
    dr = design_report()
    d = fake_data({"sosmc": 1.0, "pid": 3.0})
    cert = {"plants": 90, "cases": 360, "violations": 0, "violation_rate_upper": 0.0499}
    cert |= {"epsilon": 0.05, "confidence": 0.99, "certified": True, "reasons": []}
    cert |= {"nominal": {"deployable": True}, "requirements": []}
    broken = {"name": "overshoot_pct", "violations": 30, "worst": 12.5}
    bad = cert | {"violations": 30, "violation_rate_upper": 0.44, "certified": False}
    bad |= {"requirements": [broken], "nominal": {"deployable": False}}
    bad |= {"reasons": ["nominal plant: overshoot is 6 % > 5 %", "certificate: 30 of 90"]}
    for row in d["comparison"]["rows"]:
        row["deployable_basis"] = "nominal plant and certificate (90 fresh plants)"
    d["comparison"]["rows"][0]["certificate"] = cert
    d["comparison"]["rows"][1]["certificate"] = bad
    text = dr.build_markdown(d)
    assert "nominal plant and certificate (90 fresh plants)" in text
    assert "on 90 fresh plants" not in text, "the basis names its certificate once"
    assert "- super-twisting SMC: deployable (certificate: 0 of 90 fresh plants break" in text
    assert "| super-twisting SMC | yes | 0 / 90 | 0.0499 at 0.99 | yes (epsilon 0.05) |" in text
    assert "| PID | no | 30 / 90 | 0.44 at 0.99 | no (epsilon 0.05) | no | overshoot_pct 30" in text
    assert "- PID: not deployable: nominal plant: overshoot is 6 % > 5 %; certificate: 30" in text


def test_design_markdown_with_a_trade_off_curve() -> None:
    dr = design_report()
    d = fake_data({"sosmc": 1.0})
    pts = [
        {"cost": 12.5, "effort": 9.0, "kind": "eps", "gains": {"wt": 1.0}},
        {"cost": 13.0, "effort": 9.5, "kind": "eps", "gains": {"wt": 0.5}},
        {"cost": 12.0, "effort": 9.2, "kind": "min_cost", "gains": {"wt": 2.0}},
    ]
    front = {"points": pts, "non_dominated": [2, 0], "figure": "figures/pareto_sosmc.png"}
    d |= {"pareto": front, "pareto_note": "pareto --points 2"}
    text = dr.build_markdown(d)
    assert "| 12.5 | 9 | eps | wt = 1 |\n| 12 | 9.2 | min_cost | wt = 2 |" in text  # by effort
    assert "| 13 |" not in text and "![trade-off curve](figures/pareto_sosmc.png)" in text


def test_the_ablation_section_compares_forms_by_their_own_numbers() -> None:
    dr = design_report()
    d = fake_data({"sosmc": 1.0, "fosmc": 3.0, "pid": 4.0})
    forms = []
    for law, sched, held_out in (
        ("pid", "speed", 2.5),
        ("pid", "none", 6.0),
        ("fosmc", "none", 3.0),
    ):
        row = next(r for r in d["comparison"]["rows"] if r["controller"] == law)
        rep = dict(d["tunes"][law], out_of_sample=_block(held_out))
        forms.append({"controller": law, "settings": {"schedule": sched}, "row": row, "tune": rep})
    text = dr.build_markdown(d | {"ablation": forms})
    assert "\n## 8. What the nominal model changes" in text
    assert (
        "| PID | schedule speed | k = 1 | 11 | 12 | no | - / - | - / - | 1 / 2.5 | 3 / 3 |" in text
    )
    # p2p 2.5 and 6 against 2 deg: relative excesses 0.25 and 2.
    assert "PID: none of its 2 forms deployable; the least held-out violation (sum of " in text
    assert "excesses 0.25) with schedule speed, the most (2) with schedule none." in text
    assert "first-order SMC:" not in text.split("## 8.")[1]  # one form: nothing to compare
    assert "Not run" in dr.build_markdown(d)
