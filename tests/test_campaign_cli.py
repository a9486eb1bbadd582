"""``sosmc campaign``: quick JSON output, report and plots, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import SHORT_TOML

from toolbox.cli import main

CONFIG = SHORT_TOML
CAMPAIGN = """
[campaign]
optimizers = ["sar", "ga", "gwo"]
quick_seeds = 2
quick_budget = 60
quick_draws = 1
population = 10
chattering = false
"""


def test_quick_json_has_statistics_improvements_report_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "c.toml").write_text(CONFIG + CAMPAIGN)
    out = tmp_path / "camp"
    args = [
        "campaign",
        "--quick",
        "--json",
        "--config",
        str(tmp_path / "c.toml"),
        "--space",
        "paper",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    rep = json.loads(capsys.readouterr().out)
    paper = rep["tuning"]["paper"]
    assert set(paper["algorithms"]) == {"sar", "ga", "gwo"}
    assert {"mean", "std", "median"} <= set(paper["algorithms"]["ga"]["setpoints"]["short"])
    rows = {r["baseline"]: r for r in paper["improvement"]}
    assert set(rows) == {"ga", "gwo"}
    assert rows["ga"]["paper_pct"] == 22.0 and rows["gwo"]["paper_pct"] == 15.0
    assert paper["friedman"]["p_value"] is not None
    text = Path(rep["report"]).read_text()
    assert "## The paper's claims" in text
    assert (
        "### Out of sample: every winner re-scored on 4 fresh noise seeds x 4 fresh plants" in text
    )
    assert "RANDOM (same budget and seeds, outside the tests above)" in text
    oos = paper["out_of_sample"]
    # 2 seeds: no test could reach 5 %, so every comparison says so
    assert {r["verdict"] for r in oos["improvement"]} == {"insufficient seeds"}
    assert "**insufficient seeds**; the claim cannot be decided with 2 seeds" in text
    assert (out / "figures" / "results_convergence_paper.png").stat().st_size > 1000
    assert (out / "figures" / "results_spread.png").is_file()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--optimizers", "sar", "nope"], "unknown optimizer"),
        (["--seeds", "0"], "seeds"),
        (["--workers", "0"], "workers"),
        (["--space", "wide"], "--space"),
    ],
)
def test_bad_input_is_a_one_line_error(
    args: list[str], needle: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["campaign", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1


def test_logs_holds_the_campaign_folder_and_its_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "c.toml").write_text(CONFIG + CAMPAIGN.replace('"ga", "gwo"', '"ga"'))
    logs = tmp_path / "logs"
    args = ["campaign", "--quick", "--json", "--space", "paper", "--logs", str(logs)]
    assert main([*args, "--config", str(tmp_path / "c.toml")]) == 0
    rep = json.loads(capsys.readouterr().out)
    folder = Path(rep["folder"])
    assert folder.parent == logs / "campaigns" and (folder / "index.json").is_file()
    assert (logs / rep["run_id"] / "run.mcap").is_file()
    assert not (folder / "runs").exists()
    assert main(["runs", "--logs", str(logs), "--json"]) == 0
    assert rep["run_id"] in capsys.readouterr().out


LABELS = {"better", "worse", "equivalent", "inconclusive", "insufficient seeds"}


def comparisons(summ: dict) -> list[tuple[dict, dict, dict]]:
    """Every comparison row of a space with the standings of its two sides (reference,
    other): in sample, out of sample, and every optimizer against each baseline."""
    out = []
    for block in (summ, summ.get("out_of_sample")):
        if block:
            algs = block["algorithms"]
            ref = algs[summ["reference"]]
            out += [(r, ref, algs[r["baseline"]]) for r in block["improvement"]]
    for cal in summ.get("calibration", {}).values():
        for key, algs in (
            ("in_sample", summ["algorithms"]),
            ("out_of_sample", (summ.get("out_of_sample") or {}).get("algorithms")),
        ):
            if cal[key]:
                out += [(r, algs[r["optimizer"]], cal[key]) for r in cal[key]["against"]]
    return out  # fmt: skip


def mixed_cost_comparisons(summary: dict) -> list[str]:
    """Comparisons that set J (or violation) of a feasible winner against an infeasible
    one's, or that compare on J or violation although the winners differ in feasibility."""
    bad = []
    for space, summ in summary["tuning"].items():
        for r, a, b in comparisons(summ):
            fa, fb = a["feasible_runs"], b["feasible_runs"]
            discordant = any(x != y for x, y in zip(fa, fb, strict=False))
            if r["basis"] != "feasibility" and discordant:
                bad.append(f"{space} {r}: winners differ in feasibility, compared on {r['basis']}")
            used = [fa[s] for s in r["seeds"]] + [fb[s] for s in r["seeds"]]
            if r["basis"] == "J" and any(used) and not all(used):
                bad.append(f"{space} {r}: J of feasible and infeasible winners")
            if r["basis"] == "feasibility" and r["improvement_pct"] is not None:
                bad.append(f"{space} {r}: a J improvement on the feasibility basis")
    return bad


def test_the_mixed_comparison_check_fails_on_a_doctored_summary() -> None:
    row = {"baseline": "ga", "basis": "J", "seeds": [0, 1], "improvement_pct": 1.0}
    algs = {"sar": {"feasible_runs": [True, False]}, "ga": {"feasible_runs": [False, False]}}
    summ = {"reference": "sar", "algorithms": algs, "improvement": [row]}
    assert len(mixed_cost_comparisons({"tuning": {"paper": summ}})) == 2
    row["basis"], row["improvement_pct"] = "feasibility", None
    assert mixed_cost_comparisons({"tuning": {"paper": summ}}) == []


def test_engineering_profile_campaign_ranks_feasibility_first(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # one run per task: 60 FEs cannot be split over the profile's 4 screened restarts
    extra = "[robust]\nscreen_members = 0\n[metrics]\nsteady_window = 0.5\n"  # a 3 s step
    extra += "[certificate]\nplants = 0\n"  # the binomial minimum (90): a fast test
    (tmp_path / "c.toml").write_text(CONFIG + CAMPAIGN + extra)
    args = ["campaign", "--quick", "--json", "--profile", "engineering", "--space", "paper"]
    args += ["--config", str(tmp_path / "c.toml"), "--out", str(tmp_path / "camp")]
    assert main(args) == 0
    rep = json.loads(capsys.readouterr().out)
    paper = rep["tuning"]["paper"]
    oos = paper["out_of_sample"]
    assert oos["members"] == 8 and len(oos["noise_seeds"]) == 4  # the engineering held-out set
    assert paper["algorithms"]["sar"]["J"]["n"] == 2
    assert paper["ranking"]["infeasible_by"] == "violation"  # requirements enforced
    for block in (paper, oos, paper["calibration"]["random"]["in_sample"]):
        for a in block["algorithms"].values() if "algorithms" in block else [block]:
            assert 0.0 <= a["feasible_share"] <= 1.0
            assert (a["J_feasible"] is None) == (a["feasible"] == 0)
    rows = [r for r, _, _ in comparisons(paper)]
    assert len(rows) == 2 + 2 + 3 + 3  # 2 baselines in and out of sample, 3 vs random twice
    assert {r["decision"] for r in rows} <= LABELS
    assert all(r["verdict"] == r["decision"] for r in rows)
    assert mixed_cost_comparisons(rep) == []


def test_quick_campaign_with_a_budget_ladder_reports_every_rung(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ladder = CAMPAIGN.replace('"ga", "gwo"', '"ga"') + "budget_ladder = [40, 60]\n"
    (tmp_path / "c.toml").write_text(CONFIG + ladder)
    args = ["campaign", "--quick", "--json", "--space", "paper", "--out", str(tmp_path / "camp")]
    assert main([*args, "--config", str(tmp_path / "c.toml")]) == 0
    rep = json.loads(capsys.readouterr().out)
    rungs = rep["ladder"]["paper"]
    assert list(rungs) == ["40", "60"]  # 60 is the quick budget itself, run once
    assert list(rungs["40"]) == ["sar", "ga", "random"]
    assert rungs["60"]["ga"]["J"] == rep["tuning"]["paper"]["algorithms"]["ga"]["J"]
    sar = rungs["40"]["sar"]
    assert sar["fes"]["mean"] == 40 and sar["J"]["n"] == 2
    assert 10 <= sar["fes_to_best"]["median"] <= 40
    text = Path(rep["report"]).read_text()
    table = text.split("### Budget ladder")[1]
    st = sar["standing"]
    J = st["J_feasible"]
    cells = f"{J['mean']:.7g} | {J['std']:.3g}" if J else "no feasible winner | -"
    assert f"| 40 | SAR | {st['feasible']}/{st['n']} | {cells} |" in table
    assert "| 60 | RANDOM (calibration) |" in table
    assert rep["tasks"]["total"] == 2 * 3 * 2 + 1  # two budgets x three names x two seeds, a draw


def test_a_budget_the_screened_restarts_cannot_split_is_refused_up_front(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The engineering profile splits every run over 4 screened restarts: 100 FEs give
    25 each, below SAR's first batch (40); refused before any task or folder."""
    logs = tmp_path / "logs"
    argv = ["campaign", "--quick", "--profile", "engineering", "--budget", "100"]
    assert main([*argv, "--logs", str(logs)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "robust.screen_restarts = 4" in err
    assert "sar's initial population (40)" in err and not logs.exists()
