"""Campaign execution: local pool vs Dask give identical results; reruns resume."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from toolbox.campaign.executors import DaskCluster, LocalPool
from toolbox.campaign.runner import run_campaign
from toolbox.campaign.settings import CampaignSettings
from toolbox.config import Config

SETTINGS = CampaignSettings(
    optimizers=("sar", "ga"),
    seeds=2,
    spaces=("paper",),
    budget=50,
    population=10,
    workers=2,
    robust_draws=2,
)


@pytest.fixture(scope="module")
def pool_run(short_config: Config, tmp_path_factory: pytest.TempPathFactory) -> tuple:
    """The small campaign on the local process pool: (summary, folder)."""
    folder = tmp_path_factory.mktemp("pool")
    pool = LocalPool(2)
    try:
        return run_campaign(short_config, SETTINGS, folder, pool), folder
    finally:
        pool.close()


def task_files(folder: Path) -> dict[str, Any]:
    """Every stored result without its wall time."""
    out = {}
    for path in sorted((folder / "tasks").glob("*.json")):
        data = json.loads(path.read_text())
        data.pop("elapsed_s", None)
        out[path.name] = data
    return out


def without_times(tuning: dict[str, Any]) -> dict[str, Any]:
    """The tuning summary without the wall times of the tasks."""
    return {
        space: {
            **summ,
            "algorithms": {k: {**a, "elapsed_s": None} for k, a in summ["algorithms"].items()},
        }
        for space, summ in tuning.items()
    }


def test_local_pool_and_dask_give_identical_numbers(
    pool_run: tuple, short_config: Config, tmp_path: Path
) -> None:
    from distributed import LocalCluster

    summary, folder = pool_run
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        dask = DaskCluster(cluster.scheduler_address)
        try:
            other = run_campaign(short_config, SETTINGS, tmp_path, dask)
        finally:
            dask.close()
    assert other["executor"] == "dask" and summary["executor"] == "local"
    assert task_files(tmp_path) == task_files(folder)
    assert without_times(other["tuning"]) == without_times(summary["tuning"])


def test_summary_has_statistics_and_studies(pool_run: tuple) -> None:
    summary, folder = pool_run
    paper = summary["tuning"]["paper"]
    assert set(paper["algorithms"]) == {"sar", "ga"}
    assert paper["improvement"][0]["baseline"] == "ga"
    assert len(summary["robustness"]["rows"]) == 2
    assert summary["chattering"][0]["label"] == "SoSMC (tuned)"
    # 2 optimizers + the random-search baseline x 2 seeds, 2 draws, 4 chattering cases
    assert summary["tasks"] == {"total": 6 + 2 + 4, "ran": 12, "skipped": 0}
    index = json.loads((folder / "index.json").read_text())
    assert index["runs"] == [summary["run_id"]]


def test_rerun_after_interruption_redoes_only_missing_tasks(
    short_config: Config, tmp_path: Path
) -> None:
    subset = replace(SETTINGS, optimizers=("sar",), baselines=(), robust_draws=0, chattering=False)
    pool = LocalPool(2)
    try:
        first = run_campaign(short_config, subset, tmp_path, pool)
        stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "tasks").glob("*.json")}
        full = replace(SETTINGS, baselines=(), robust_draws=0, chattering=False)
        second = run_campaign(short_config, full, tmp_path, pool)
        lost = sorted((tmp_path / "tasks").glob("tune-ga-*.json"))[0]
        lost.unlink()  # as if the campaign had been killed before this task finished
        third = run_campaign(short_config, full, tmp_path, pool)
    finally:
        pool.close()
    assert first["tasks"]["ran"] == 2
    assert second["tasks"] == {"total": 4, "ran": 2, "skipped": 2}
    assert third["tasks"] == {"total": 4, "ran": 1, "skipped": 3}
    for name, stamp in stamps.items():
        assert (tmp_path / "tasks" / name).stat().st_mtime_ns == stamp
    assert without_times(third["tuning"]) == without_times(second["tuning"])


def test_winners_are_rescored_out_of_sample(pool_run: tuple, short_config: Config) -> None:
    from toolbox.tuning.run import tune

    summary, folder = pool_run
    paper = summary["tuning"]["paper"]
    oos = paper["out_of_sample"]
    assert oos["label"] == "out of sample" and len(oos["noise_seeds"]) == 4
    # the held-out cost of a task is tune()'s out-of-sample cost of the same run
    task = json.loads(sorted((folder / "tasks").glob("tune-sar-*-s000-*.json"))[0].read_text())
    res = tune(short_config, optimizer="sar", space="paper", budget=50, population=10, seed=0,
               threads=1)  # fmt: skip
    assert res.out_of_sample is not None
    assert task["out_of_sample"]["cost"] == res.out_of_sample["cost"]
    assert task["cost"] == res.cost != task["out_of_sample"]["cost"]
    assert oos["algorithms"]["sar"]["runs"][0] == task["out_of_sample"]["cost"]
    # the held-out standing is the task's, on every held-out case
    assert task["out_of_sample"]["feasible"] == oos["algorithms"]["sar"]["feasible_runs"][0]
    assert task["out_of_sample"]["deployable"] == res.out_of_sample["deployable"]
    # 2 seeds can never be significant: the verdict says so, in sample and out of sample
    for row in (oos["improvement"][0], paper["improvement"][0]):
        assert row["decision"] == row["verdict"] == "insufficient seeds"
        assert row["claim_held"] is None


def test_random_search_is_a_calibration_row_outside_the_tests(pool_run: tuple) -> None:
    summary, folder = pool_run
    paper = summary["tuning"]["paper"]
    assert "random" not in paper["algorithms"]
    assert len(paper["friedman"]["mean_ranks"]) == 2  # sar, ga only
    cal = paper["calibration"]["random"]
    stored = [
        json.loads(p.read_text())
        for p in sorted((folder / "tasks").glob("tune-random-paper-*.json"))
    ]
    assert cal["in_sample"]["runs"] == [r["cost"] for r in stored]
    assert cal["out_of_sample"]["runs"] == [r["out_of_sample"]["cost"] for r in stored]
    assert cal["in_sample"]["feasible_share"] == sum(r["feasible"] for r in stored) / 2
    # every optimizer against random search, not only the reference
    against = cal["in_sample"]["against"]
    assert [r["optimizer"] for r in against] == ["sar", "ga"]
    assert {r["decision"] for r in against} == {"insufficient seeds"}  # 2 seeds


def test_fixed_target_is_met_by_the_run_that_found_the_best(pool_run: tuple) -> None:
    summary, _ = pool_run
    paper = summary["tuning"]["paper"]
    ft = paper["fixed_target"]
    costs = [c for a in paper["algorithms"].values() for c in a["runs"]]
    costs += paper["calibration"]["random"]["in_sample"]["runs"]
    assert ft["best"] == min(costs)
    assert sum(a["hits"] for a in ft["algorithms"].values()) >= 1
    assert set(ft["algorithms"]) == {"sar", "ga", "random"}


def test_budget_ladder_repeats_the_runs_at_each_budget(
    short_config: Config, tmp_path: Path
) -> None:
    ladder = replace(
        SETTINGS, optimizers=("sar",), baselines=(), robust_draws=0, chattering=False,
        budget_ladder=(30, 50),
    )  # fmt: skip
    pool = LocalPool(2)
    try:
        out = run_campaign(short_config, ladder, tmp_path, pool)
    finally:
        pool.close()
    rungs = out["ladder"]["paper"]
    assert list(rungs) == ["30", "50"]  # ascending, the campaign's own budget included
    assert rungs["50"]["sar"]["J"] == out["tuning"]["paper"]["algorithms"]["sar"]["J"]
    assert rungs["30"]["sar"]["J"]["n"] == 2
    assert rungs["30"]["sar"]["out_of_sample"] is not None
    assert rungs["30"]["sar"]["fes"]["mean"] == 30 and rungs["50"]["sar"]["fes"]["max"] == 50
    assert rungs["30"]["sar"]["fes_to_best"]["max"] <= 30
    assert out["tasks"] == {"total": 4, "ran": 4, "skipped": 0}  # 50 is not run twice
