"""Phi from the NLP, the eq. 15 conditions, the synthesis and closed-loop behaviour."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from toolbox.cli import main
from toolbox.config import Config
from toolbox.config_io import from_dict
from toolbox.errors import ConfigError
from toolbox.sim.closed_loop import simulate
from toolbox.sim.setup import build_closed_loop
from toolbox.symbolic.conditions import levant_check, moreno_osorio_check, sup_a_dot
from toolbox.symbolic.envelope import Envelope, load_envelope
from toolbox.symbolic.report import check_conditions, derivation_for

LAM, WT = 0.5, 1.0


@pytest.fixture(scope="module")
def report() -> dict[str, Any]:
    return check_conditions(Config(), [LAM, 0.5, 1.5, WT], Envelope()).to_dict()


def _checks(rep: dict[str, Any], mu1: float, mu2: float) -> tuple[bool, bool]:
    args = (rep["Phi"], rep["Gamma_m"], rep["Gamma_M"], mu1, mu2)
    return bool(levant_check(*args)["holds"]), bool(moreno_osorio_check(*args)["holds"])


def test_phi_bounds_random_samples_of_the_envelope() -> None:
    env = Envelope()
    _, der = derivation_for(Config())
    bound = sup_a_dot(der, env, LAM)
    samples = env.sample(20000, np.random.default_rng(123))
    sampled = np.abs(np.asarray(der.a_dot_function().map(20000)(samples.T, LAM))).ravel()
    assert bound.Phi >= sampled.max()
    assert bound.Phi >= bound.sampled_max


def test_gamma_range_and_default_gains_fail(report: dict[str, Any]) -> None:
    C3 = report["C3"]
    assert report["Gamma_m"] == pytest.approx(WT * C3 * 0.8)
    assert report["Gamma_M"] == pytest.approx(WT * C3 * 1.2)
    assert not report["levant"]["holds"] and report["levant"]["mu1_margin"] < 0
    assert not report["moreno_osorio"]["holds"] and report["moreno_osorio"]["Phi_margin"] < 0


def test_synthesised_gains_satisfy_both_with_the_safety_margin(report: dict[str, Any]) -> None:
    syn = report["synthesis"]
    args = (report["Phi"], report["Gamma_m"], report["Gamma_M"], syn["mu1"], syn["mu2"])
    lv, mo = levant_check(*args), moreno_osorio_check(*args)
    assert lv["holds"] and mo["holds"]
    assert lv["mu1_margin"] == pytest.approx(0.2)
    assert lv["mu2sq_margin"] == pytest.approx(0.2)
    assert mo["Phi_margin"] > 0.0


def test_gains_far_below_the_conditions_fail(report: dict[str, Any]) -> None:
    syn = report["synthesis"]
    assert _checks(report, 0.1 * syn["mu1"], syn["mu2"]) == (False, False)
    assert _checks(report, syn["mu1"], 0.05 * syn["mu2"]) == (False, False)


def _worst_case_signals() -> tuple[Any, Any]:
    """30 deg step, no noise, d(t) = 0.02 + 0.08 sin(0.6 t): |d| <= 0.1, |d_dot| <= 0.048."""
    cl = build_closed_loop(Config(), scenarios=("setpoint2",))
    sig = cl.signals[0]

    def d(t: np.ndarray) -> np.ndarray:
        return 0.02 + 0.08 * np.sin(0.6 * t)

    t, dt = sig.t, sig.dt
    dist = np.stack([d(t), d(t + dt / 2), d(t + dt)])
    return cl, dataclasses.replace(sig, dist=dist, noise=np.zeros_like(sig.noise))


def _converges(x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """|x| starts large and stays below 0.02 rad/s from t = 10 s on (per candidate)."""
    return (np.abs(x[:, 0]) > 0.1) & (np.abs(x[:, t >= 10.0]).max(axis=1) < 0.02)


def test_synthesised_and_popular_gains_converge(report: dict[str, Any]) -> None:
    """Seeber & Horn 2017: the loop gains k2 = Gamma_m mu1 = 1.1 L, k1 = Gamma_m mu2 =
    1.5 sqrt(L) with L = Phi fail both sufficient conditions and yet converge."""
    L, Gm = report["Phi"], report["Gamma_m"]
    popular = (1.1 * L / Gm, 1.5 * math.sqrt(L) / Gm)
    assert _checks(report, *popular) == (False, False)
    syn = report["synthesis"]
    cl, sig = _worst_case_signals()
    gains = np.array([[LAM, syn["mu1"], syn["mu2"], WT], [LAM, *popular, WT]])
    tr = simulate(cl.model, cl.law, gains, sig)
    assert not tr.diverged.any()
    assert _converges(tr.traces["x"], sig.t).all()


def test_envelope_toml_matches_defaults_and_rejects_unknown_keys() -> None:
    assert (
        load_envelope(Path(__file__).parents[1] / "experiments/configs/envelope.toml") == Envelope()
    )
    with pytest.raises(ConfigError, match="unknown key 'v_maxx'"):
        from_dict(Envelope, {"v_maxx": 1.0}, "envelope")
    with pytest.raises(ConfigError, match="kappa_min"):
        Envelope(kappa_min=1.5, kappa_max=1.0)


def test_conditions_command_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["conditions", "--json", "--gains", "0.5,20,30,1"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("Phi", "Gamma_m", "Gamma_M", "levant", "moreno_osorio", "synthesis"):
        assert key in out
    assert out["levant"]["holds"] and out["moreno_osorio"]["holds"]
    assert main(["conditions", "--gains", "1,2"]) == 2
