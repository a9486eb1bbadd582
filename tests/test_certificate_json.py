"""The certificate as the command line prints it: the JSON block of ``tune`` and ``certify``.

A user scripts against these keys (``certificate.deployable``,
``violation_rate_upper``, ``plants``...), and ``certify --gains <tune's design>``
must give tune's verdict back from the command line alone.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from test_certificate import CHEAP
from test_cli import run_cli

from toolbox.config_io import dumps_toml

#: The keys of the certificate block a script may rely on, with their types.
KEYS = {
    "plants": int,
    "cases": int,
    "violations": int,
    "violation_rate_upper": float,
    "epsilon": float,
    "confidence": float,
    "seed": int,
    "deployable": bool,
    "certified": bool,
    "allowed_violations": int,
    "minimum_plants": int,
    "worst": dict,
    "requirements": list,
    "reasons": list,
    "nominal": dict,
}
#: What differs between two runs of one certificate, or names the run.
VOLATILE = ("elapsed_s", "run_dir", "mcap", "rrd", "controller", "gains")


def _shape(cert: dict) -> None:
    """The block has every key of :data:`KEYS` with its type, and its numbers agree."""
    for key, kind in KEYS.items():
        assert isinstance(cert[key], kind), (key, cert[key])
    assert cert["cases"] == cert["plants"] * len(cert["scenarios"])
    assert 0 <= cert["violations"] <= cert["plants"]
    assert 0.0 < cert["violation_rate_upper"] <= 1.0
    assert cert["certified"] == (cert["violation_rate_upper"] <= cert["epsilon"])
    assert cert["deployable"] == (cert["nominal"]["deployable"] and cert["certified"])
    assert cert["certified"] == (cert["violations"] <= cert["allowed_violations"])
    assert set(cert["worst"]) == {r["name"] for r in cert["requirements"]}
    assert (not cert["reasons"]) == cert["deployable"]


@pytest.fixture
def cheap_toml(tmp_path: Path) -> Path:
    path = tmp_path / "cheap.toml"
    path.write_text(dumps_toml(CHEAP))
    return path


def test_tune_json_certificate_and_certify_agree(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, cheap_toml: Path
) -> None:
    base = ["--profile", "engineering", "--config", str(cheap_toml), "--logs", str(tmp_path)]
    code, out, _ = run_cli(capsys, "tune", *base, "--budget", "40", "--population", "10",
                           "--seed", "1", "--json")  # fmt: skip
    assert code in (0, 3)
    rep = json.loads(out)
    cert = rep["certificate"]
    _shape(cert)
    assert rep["deployable"] == cert["deployable"]
    assert rep["deployable_reasons"] == [r.removeprefix("nominal plant: ") for r in cert["reasons"]]
    assert "gains" not in cert, "tune's block leaves the design to `best`"
    assert cert["plants"] == 11 and cert["seed"] == 0  # epsilon 0.2 at 90 %: the minimum
    gains = ",".join(repr(float(v)) for v in rep["best"].values())
    argv = ["certify", *base, "--gains", gains, "--no-record", "--json"]
    code, out, _ = run_cli(capsys, *argv)
    again = json.loads(out)
    assert code == 0
    _shape(again)
    assert again["gains"] == rep["best"] and again["controller"] == "sosmc"
    same = {k: v for k, v in again.items() if k not in VOLATILE}
    assert same == {k: v for k, v in cert.items() if k not in VOLATILE}
    code, out, _ = run_cli(capsys, *argv, "--seed", "123456")
    other = json.loads(out)
    _shape(other)
    assert other["seed"] == 123456 and other["streams"] != cert["streams"]


def test_paper_tune_carries_a_certificate_saying_why_not(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The paper profile only reports its requirements; its design is certified all the
    same, and the block says that it is not deployable and why."""
    cfg = tmp_path / "one.toml"
    cfg.write_text(
        '[simulation]\nscenarios = ["setpoint1"]\n'
        "[certificate]\nepsilon = 0.2\nconfidence = 0.9\n"  # 11 plants: a fast test
    )
    argv = ["tune", "--config", str(cfg), "--budget", "20", "--population", "10", "--json"]
    code, out, _ = run_cli(capsys, *argv, "--logs", str(tmp_path))
    assert code == 0
    rep = json.loads(out)
    cert = rep["certificate"]
    _shape(cert)
    assert rep["requirements_mode"] == "report" and not cert["deployable"]
    assert cert["plants"] == 11 and cert["reasons"]
    assert rep["deployable_reasons"] == [r.removeprefix("nominal plant: ") for r in cert["reasons"]]
    nominal = [r for r in cert["reasons"] if r.startswith("nominal plant: ")]
    assert len(nominal) == len(cert["nominal"]["deployable_reasons"])
    if not cert["certified"]:  # the count, then one sentence per requirement broken
        broken = [r for r in cert["requirements"] if r["violations"]]
        box = cert["reasons"][len(nominal) :]
        assert box[0].startswith(f"certificate: {cert['violations']} of 11 fresh plants")
        assert len(box) == 1 + len(broken) and all(math.isfinite(r["worst"]) for r in broken)


def test_a_screened_budget_below_the_optimizers_first_batch_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """Four restarts of 20 FEs each cannot start SAR (its first batch is 2 x 20): refused
    before anything runs, naming the budget and the restarts (was an optimizer error)."""
    logs = tmp_path / "logs"
    argv = ["tune", "--profile", "engineering", "--budget", "80", "--logs", str(logs)]
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "tuning.budget = 80 split over robust.screen_restarts = 4" in err
    assert "sar's initial population (40)" in err and "budget >= 160" in err
    assert not logs.exists()
