"""The budget ladder's cells: costs, FEs used and FEs to each run's final best."""

from __future__ import annotations

from typing import Any

from toolbox.campaign.ladder import ladder_cell, ladder_summary


def run(seed: int, budget: int, best: list[float], oos: float | None = None) -> dict[str, Any]:
    """A stored task result with a batch history of 10 FEs per batch."""
    fes = list(range(10, 10 * len(best) + 1, 10))
    out: dict[str, Any] = {
        "task": {"optimizer": "sar", "space": "paper", "seed": seed, "budget": budget},
        "cost": best[-1],
        "evaluations": fes[-1],
        "history": {"best": best, "fes": fes, "mean": best},
        "feasible": True,
        "violation": 0.0,
        "rmse_deg": [best[-1]],
    }
    if oos is not None:
        out["out_of_sample"] = {
            "cost": oos,
            "feasible": oos < 2,
            "violation": 0.0 if oos < 2 else 0.5,
            "rmse_deg": [oos],
        }
    return out


def test_fes_to_best_is_where_the_best_so_far_settles() -> None:
    improving = run(0, 40, [5.0, 4.0, 3.0, 3.0])  # final best from 30 FEs on
    # Feasibility rules: a feasible point of higher J replaces an infeasible one at 20 FEs.
    constrained = run(1, 40, [2.0, 6.0, 6.0, 6.0])
    cell = ladder_cell([improving, constrained])
    assert (cell["fes_to_best"]["min"], cell["fes_to_best"]["max"]) == (20.0, 30.0)
    assert cell["fes"]["mean"] == 40.0 and cell["J"]["mean"] == 4.5
    assert cell["out_of_sample"] is None  # not every run was re-scored


def test_ladder_summary_orders_budgets_and_keeps_held_out_costs() -> None:
    rows = [run(0, 200, [1.0] * 20, oos=1.5), run(0, 50, [2.0] * 5, oos=2.5), run(0, 70, [0.5])]
    out = ladder_summary(rows, ["sar"], (200, 50))
    assert list(out["paper"]) == ["50", "200"]  # ascending; 70 is not on the ladder
    assert out["paper"]["50"]["sar"]["out_of_sample"]["mean"] == 2.5
    assert out["paper"]["200"]["sar"]["fes_to_best"]["median"] == 10.0
    # held out, the 50-FE run breaks a requirement: no J of a feasible winner there
    assert out["paper"]["50"]["sar"]["out_of_sample_standing"]["J_feasible"] is None
    assert out["paper"]["200"]["sar"]["out_of_sample_standing"]["feasible_share"] == 1.0


def test_each_rung_ranks_feasibility_first() -> None:
    cheap = {**run(0, 50, [1.0]), "feasible": False, "violation": 0.2}
    cheap["task"] = {**cheap["task"], "optimizer": "random"}
    good = run(0, 50, [3.0])
    cells = ladder_summary([cheap, good], ["sar", "random"], (50,))["paper"]["50"]
    assert cells["sar"]["mean_rank"] == 1.0 and cells["random"]["mean_rank"] == 2.0
    assert cells["random"]["standing"]["infeasible"]["violation"]["mean"] == 0.2
