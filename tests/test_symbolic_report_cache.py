"""The eq. 15 report is computed once per input and read back unchanged from the cache."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from toolbox.config import Config
from toolbox.control.base import NominalModel
from toolbox.symbolic import report
from toolbox.symbolic.envelope import Envelope
from toolbox.symbolic.model import derive_sliding
from toolbox.symbolic.report import check_conditions
from toolbox.symbolic.report_cache import _decode, _encode

GAINS = [0.5, 20.0, 30.0, 1.0]


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("SOSMC_CACHE_DIR", str(tmp_path))
    return tmp_path


def _no_compute(*args: object) -> None:
    raise AssertionError("computed although cached")


def test_cached_report_equals_computed(cache: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fresh = check_conditions(Config(), GAINS, cache=False)
    assert not list(cache.glob("conditions_*.json")), "cache=False stores nothing"
    stored = check_conditions(Config(), GAINS)
    (entry,) = cache.glob("conditions_*.json")
    monkeypatch.setattr(report, "_report", _no_compute)
    again = check_conditions(Config(), GAINS)
    assert again == stored
    timing = {"nlp_seconds", "certify_seconds"}
    for key, value in fresh.to_dict().items():
        if key not in timing:
            assert json.dumps(getattr(again, key)) == json.dumps(value), key
    assert again.levant["mu2_required"] == fresh.levant["mu2_required"]
    # Another input is another entry; a damaged entry is recomputed.
    with pytest.raises(AssertionError, match="computed"):
        check_conditions(Config(), GAINS, Envelope(certify_tol=0.02))
    entry.write_text("{not json")
    with pytest.raises(AssertionError, match="computed"):
        check_conditions(Config(), GAINS)


def test_a_plant_a_hair_apart_is_another_entry(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """CasADi prints constants to 6 digits; the key must still tell the plants apart."""
    check_conditions(Config(), GAINS)
    model, _ = report.derivation_for(Config())
    c = model.coefficients
    hair = replace(model, coefficients=replace(c, Yvv=c.Yvv * (1.0 + 1e-7)))
    nominal = NominalModel.from_paper_form(hair.paper_form, Config().controller.nominal_scale)
    derived = (hair, derive_sliding(hair, nominal, True))
    monkeypatch.setattr(report, "derivation_for", lambda cfg: derived)
    monkeypatch.setattr(report, "_report", _no_compute)
    with pytest.raises(AssertionError, match="computed"):
        check_conditions(Config(), GAINS)


def test_non_finite_values_round_trip() -> None:
    value = {"a": [float("inf"), -float("inf"), 1.5], "b": {"c": float("nan")}}
    back = json.loads(json.dumps(_encode(value), allow_nan=False), object_hook=_decode)
    assert back["a"] == value["a"] and back["b"]["c"] != back["b"]["c"]
