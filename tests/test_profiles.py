"""Profiles: shipped files that load, paper = the defaults, layering, the command line."""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path

import pytest

from toolbox.cli import main
from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.profiles import PROFILES, layer, load_profile, profile_path, profile_text


def _keys(obj: object, prefix: str = "") -> set[str]:
    """Dotted names of every leaf field of a config dataclass."""
    out: set[str] = set()
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out |= _keys(value, f"{prefix}{f.name}.")
        else:
            out.add(f"{prefix}{f.name}")
    return out


def _file_keys(table: dict, prefix: str = "") -> set[str]:
    out: set[str] = set()
    for k, v in table.items():
        out |= _file_keys(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}"}
    return out


def test_paper_profile_is_exactly_the_defaults() -> None:
    assert load_profile("paper") == Config()


def test_engineering_profile_differs_where_it_says() -> None:
    eng, paper = load_profile("engineering"), Config()
    assert eng.plant.rudder_rate_max_deg_s == 20.0
    assert eng.requirements.enforced and not paper.requirements.enforced
    assert eng.robust.members == 16 and paper.robust.members == 0
    assert (eng.robust.noise_seeds, eng.robust.noise_pairing) == (16, "cycle")
    assert (paper.robust.noise_seeds, paper.robust.noise_pairing) == (1, "all")
    assert eng.controller.sosmc.discretisation == "implicit"
    assert paper.controller.sosmc.discretisation == "explicit"
    assert (eng.campaign.quick_seeds, eng.campaign.quick_budget) == (2, 160)
    assert (eng.robust.screen_members, eng.robust.screen_restarts) == (256, 4)
    assert paper.robust.screen_members == 0
    assert (eng.tuning.budget, paper.tuning.budget) == (6000, 2000)
    assert (eng.certificate.size, paper.certificate.size) == (700, 90)
    same = dataclasses.replace(
        eng,
        plant=paper.plant,
        controller=paper.controller,
        requirements=paper.requirements,
        robust=paper.robust,
        campaign=paper.campaign,
        tuning=dataclasses.replace(eng.tuning, budget=paper.tuning.budget),
        certificate=paper.certificate,
    )
    assert same == paper
    assert math.isinf(paper.plant.rudder_rate_max_deg_s)


def test_engineering_requirements_keep_the_issue_limits() -> None:
    """The limits are the paper profile's; what changes is what the rudder peak-to-peak
    counts and the tuning's margin. The paper profile keeps the whole peak-to-peak, no margin."""
    eng, paper = load_profile("engineering").requirements, Config().requirements
    assert eng.limits == paper.limits
    assert (eng.p2p_basis, eng.plant_share, eng.tuning_margin) == ("excess_exact", 1.0, 0.1)
    assert (paper.p2p_basis, paper.plant_share, paper.tuning_margin) == ("total", 1.0, 0.0)
    assert paper.for_tuning() is paper
    tight = eng.for_tuning()
    assert tight.overshoot_pct == pytest.approx(4.5)
    assert tight.final_rudder_p2p_deg == pytest.approx(1.8)
    assert math.isinf(tight.settling_time_s) and tight.p2p_basis == "excess_exact"


@pytest.mark.parametrize("name", PROFILES)
def test_profiles_list_every_key(name: str) -> None:
    """A user who copies a profile sees every setting (custom scenarios are optional)."""
    with profile_path(name).open("rb") as fh:
        listed = _file_keys(tomllib.load(fh))
    assert _keys(Config()) - {"simulation.custom"} <= listed


def test_config_file_is_laid_over_the_profile(tmp_path: Path) -> None:
    mine = tmp_path / "mine.toml"
    mine.write_text("[plant]\nrudder_rate_max_deg_s = 30.0\n[requirements]\novershoot_pct = 2.0\n")
    cfg = load_profile("engineering", mine)
    assert cfg.plant.rudder_rate_max_deg_s == 30.0 and cfg.plant.speed == 1.5
    assert cfg.requirements.overshoot_pct == 2.0 and cfg.requirements.enforced
    assert layer({"a": {"b": 1, "c": 2}, "d": [1]}, {"a": {"b": 3}, "d": [2]}) == {
        "a": {"b": 3, "c": 2}, "d": [2],
    }  # fmt: skip


def test_unknown_keys_and_profiles_are_refused(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nspeeed = 1.0\n")
    with pytest.raises(ConfigError, match=r"bad.toml \(over profile engineering\).*speeed"):
        load_profile("engineering", bad)
    with pytest.raises(ConfigError, match=r"bad\.toml.*speeed"):
        load_profile(str(bad))
    with pytest.raises(ConfigError, match="unknown profile"):
        load_profile("fast")


def _cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_profile_command_prints_a_file_to_copy(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, out, _ = _cli(capsys, "profile", "engineering")
    assert code == 0 and out == profile_text("engineering")
    mine = tmp_path / "mine.toml"
    mine.write_text(out)
    assert load_profile(None, mine) == load_profile("engineering")
    code, out, _ = _cli(capsys, "profile", "paper", "--resolved")
    assert code == 0 and tomllib.loads(out)["plant"]["speed"] == 1.5
    code, _, err = _cli(capsys, "profile", "nope")
    assert code == 2 and "unknown profile" in err


def test_simulate_with_the_engineering_profile(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    argv = ["simulate", "--profile", "engineering", "--scenario", "setpoint1", "--json"]
    code, out, _ = _cli(capsys, *argv, "--logs", str(tmp_path))
    assert code == 0
    rep = json.loads(out)
    assert rep["requirements_mode"] == "enforce"
    row = rep["scenarios"][0]
    for key in ("overshoot_pct", "final_max_abs_error_deg", "final_rudder_p2p_deg"):
        assert isinstance(row[key], float)
    assert {r["name"] for r in rep["requirements"]} >= {"rudder_rate_rms_deg_s", "limit_fraction"}
    assert rep["deployable"] == all(r["met"] for r in rep["requirements"])
    assert row["requirements_met"] == rep["deployable"]  # one scenario: the same verdict
    code, _, err = _cli(capsys, *argv, "--from-run", "latest", "--logs", str(tmp_path))
    assert code == 2 and "--profile and --from-run" in err


def test_tune_reports_the_winners_requirements(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The winner's requirements are those `simulate` gives for its gains (the nominal
    plant), deployable needs them and the certificate, and the text output says
    whether it is deployable and why not."""
    common = ["--scenario", "setpoint2"]
    cfg = tmp_path / "one.toml"
    cfg.write_text('[simulation]\nscenarios = ["setpoint2"]\n')
    argv = ["tune", "--profile", "paper", "--config", str(cfg), "--budget", "30"]
    code, out, _ = _cli(capsys, *argv, "--population", "10", "--json", "--logs", str(tmp_path))
    assert code == 0
    rep = json.loads(out)
    unmet = [r for r in rep["requirements"] if not r["met"]]
    cert = rep["certificate"]
    assert rep["deployable"] == (not unmet and cert["certified"]) == cert["deployable"]
    tag = "nominal plant: "
    nominal = [r.removeprefix(tag) for r in cert["reasons"] if r.startswith(tag)]
    box = [r for r in cert["reasons"] if not r.startswith(tag)]
    assert len(nominal) == len(unmet) and rep["deployable_reasons"] == nominal + box
    gains = ",".join(str(v) for v in rep["best"].values())
    code, out, _ = _cli(
        capsys, "simulate", *common, "--gains", gains, "--json", "--logs", str(tmp_path)
    )
    sim = json.loads(out)
    for a, b in zip(rep["requirements"], sim["requirements"], strict=True):
        assert a["name"] == b["name"] and a["met"] == b["met"]
        if isinstance(a["value"], float):
            assert a["value"] == pytest.approx(b["value"], rel=1e-9, abs=1e-9)
    code, out, _ = _cli(capsys, *argv, "--population", "10", "--logs", str(tmp_path))
    assert code == 0
    assert ("NOT deployable" in out) == (not rep["deployable"])
    for reason in rep["deployable_reasons"]:
        assert reason in out


def test_the_light_option_module_knows_every_profile() -> None:
    from toolbox.commands.options import PROFILE_NAMES
    from toolbox.profiles import PROFILES

    assert PROFILE_NAMES == PROFILES
