"""The trade-off sweep: the non-dominated filter, a small sweep, the command and its errors."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from toolbox.cli import main
from toolbox.config import Config
from toolbox.control.gains import gains_to_dict
from toolbox.profiles import load_profile
from toolbox.sim.settings import SimulationSettings
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.pareto import ParetoResult, effort_grid, eps_violation, pareto, run_seeds
from toolbox.tuning.pareto_result import ParetoPoint, non_dominated, select
from toolbox.tuning.run import tune
from toolbox.tuning.sweep import Logged, effort_span, feasible_range, ranking, warm_start

ONE = Config(simulation=SimulationSettings(scenarios=("setpoint1",)))
SMALL = {"points": 3, "budget": 30, "population": 10, "seed": 0}
TOML = '[simulation]\nscenarios = ["setpoint1"]\n[tuning]\nbudget = 20\npopulation = 10\n'


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse errors
        code = int(exc.code or 0)
    out, err = capsys.readouterr()
    return code, out, err


def test_non_dominated_on_hand_made_points() -> None:
    F = [(1, 5), (2, 3), (3, 4), (4, 1), (2, 3), (np.nan, 0), (5, 5), (1, 6)]
    # (3, 4) and (5, 5) are dominated by (2, 3), (1, 6) by (1, 5); equal rows both stay;
    # a NaN row never stays although its second value is the best.
    assert non_dominated(F).tolist() == [0, 1, 3, 4]
    assert non_dominated(F, chunk=3).tolist() == [0, 1, 3, 4]
    three = [(1, 1, 1), (0, 2, 2), (1, 1, 2), (2, 0, 3)]
    assert non_dominated(three).tolist() == [0, 1, 3]
    assert non_dominated(np.empty((0, 2))).tolist() == []
    with pytest.raises(ValueError, match="shape"):
        non_dominated([1.0, 2.0])


def test_non_dominated_matches_pymoo() -> None:
    sorting = pytest.importorskip("pymoo.util.nds.non_dominated_sorting")
    F = np.random.default_rng(0).integers(0, 20, size=(300, 2)).astype(float)
    expected = sorting.NonDominatedSorting().do(F, only_non_dominated_front=True)
    assert sorted(non_dominated(F).tolist()) == sorted(np.asarray(expected).tolist())


def point(source: str, effort: float, cost: float, gain: float, violation: float = 0.0):
    return ParetoPoint(0, "eps", source, 0, None, cost, cost, effort, violation, {"kp": gain})


def test_select_keeps_winners_and_front_candidates_once() -> None:
    pts = [
        point("winner", 10.0, 2.0, 1.0),
        point("winner", 5.0, 3.0, 2.0, violation=0.5),  # infeasible: off the front
        point("candidate", 10.0, 2.0, 1.0),  # the first winner again: dropped
        point("candidate", 5.0, 3.0, 2.0),  # the infeasible winner, feasible as a design
        point("candidate", 20.0, 3.0, 3.0),  # dominated: dropped
        point("candidate", 1.0, 4.0, 4.0),
    ]
    kept, front = select(pts)
    assert [p.gains["kp"] for p in kept] == [1.0, 2.0, 2.0, 4.0]
    assert [kept[i].effort for i in front] == [10.0, 5.0, 1.0]


def test_seeds_and_grid() -> None:
    assert run_seeds(3, 4) == run_seeds(3, 4) and len(set(run_seeds(3, 4))) == 4
    assert run_seeds(3, 4)[:2] != run_seeds(4, 4)[:2]
    assert effort_grid(2.0, 10.0, 4) == [2.0, 4.0, 6.0, 8.0]
    assert effort_grid(3.0, 3.0, 2) == [3.0, 3.0] and effort_grid(np.inf, np.inf, 2)[1] == np.inf


def test_effort_limit_violation_is_the_normalised_excess() -> None:
    E = np.array([5.0, 12.0, np.nan])
    assert eps_violation(E, 10.0).tolist() == [0.0, pytest.approx(0.2), np.inf]
    assert eps_violation(E, np.inf).tolist() == [0.0, 0.0, 0.0]
    assert eps_violation(np.array([0.0, 3.0]), 0.0).tolist() == [0.0, 3.0]


def logged(cost, effort, req, constrained=True) -> Logged:
    n = len(cost)
    x = np.arange(n, dtype=float)[:, None]
    return Logged(x, x, *map(np.array, (cost, effort, np.zeros(n), req)), constrained=constrained)


def test_archive_ranks_designs_by_each_runs_rules() -> None:
    a = logged([3.0, 1.0, 2.0, 0.5, 1e6], [5.0, 9.0, 4.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.2, 0.0])
    # feasible by J (the penalty too), then the infeasible by violation (Deb's rules)
    assert ranking(a, math.inf, False, 1e6).tolist() == [1, 2, 0, 4, 3]
    assert ranking(a, 6.0, False, 1e6).tolist() == [2, 0, 4, 3, 1]  # 1 breaks E <= 6 by 0.5
    assert ranking(a, math.inf, True, 1e6).tolist() == [2, 0, 1, 4, 3]  # by effort
    assert warm_start(a, 2, 6.0, False, 1e6).tolist() == [[2.0], [0.0]]
    assert len(warm_start(a, 9, 6.0, False, 1e6)) == 5
    # E_lo: the least effort met (4); E_hi: the effort of the least J met (9); 4 breaks req.
    assert feasible_range(a, 1e6) == (4.0, 9.0)
    assert feasible_range(logged([1.0], [2.0], [0.1]), 1e6) is None
    assert effort_span(a, 1e6, 7.0) == ((4.0, 9.0), "feasible")
    none_met = logged([1.0, 2.0], [2.0, 3.0], [0.1, 0.05])  # no design met: the cost end's
    assert effort_span(none_met, 1e6, 7.0) == ((7.0, 7.0), "min_cost")
    assert effort_span(none_met, 1e6, np.nan) == ((np.inf, np.inf), "min_cost")
    assert logged([1.0], [2.0], [0.0], constrained=False).scored(math.inf, False, 1e6)[1] is None


@pytest.fixture(scope="module")
def sweep() -> ParetoResult:
    return pareto(ONE, **SMALL)


def test_small_sweep_front_respects_each_eps(sweep: ParetoResult) -> None:
    rep = sweep.to_dict()
    winners = [p for p in rep["points"] if p["source"] == "winner"]
    assert [p["kind"] for p in winners] == ["min_cost", "eps", "eps", "eps", "min_effort"]
    assert [p["eps"] for p in winners[1:-1]] == rep["eps"]
    assert rep["settings"]["eps_basis"] == ["feasible"] * 3  # nothing enforced: all feasible
    # warm-started from every run before it, the low-effort end is the lowest winner
    assert winners[-1]["effort"] == min(p["effort"] for p in winners)
    assert rep["non_dominated"], "a sweep has a front"
    F = np.array([(p["effort"], p["cost"]) for p in rep["points"]])
    for i in rep["non_dominated"]:
        p = rep["points"][i]
        assert p["feasible"] and (p["eps"] is None or p["effort"] <= p["eps"])
        feasible = [j for j, q in enumerate(rep["points"]) if q["feasible"]]
        dominated = (F[feasible] <= F[i]).all(axis=1) & (F[feasible] < F[i]).any(axis=1)
        assert not dominated.any()
    # each limit lies in the range found feasible, whose best designs seed the run: met
    assert all(p["feasible"] and p["effort"] <= p["eps"] for p in winners[1:-1])
    front = sweep.front()
    assert min(rep["eps"]) >= front[0].effort  # no limit below the least feasible effort
    assert rep["evaluations"] == 5 * SMALL["budget"] and set(rep["points"][0]["gains"]) == {
        "lam",
        "mu1",
        "mu2",
        "wt",
    }


def test_sweep_simulates_exactly_its_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    simulated = []
    costs = TuningObjective.scenario_costs

    def counting(self: TuningObjective, gains: np.ndarray) -> object:
        simulated.append(len(gains))
        return costs(self, gains)

    monkeypatch.setattr(TuningObjective, "scenario_costs", counting)
    rep = pareto(ONE, **{**SMALL, "points": 2}).to_dict()
    assert sum(simulated) == rep["evaluations"] == 4 * SMALL["budget"]


def test_sweep_is_deterministic_and_candidates_extend_the_front(sweep: ParetoResult) -> None:
    only = pareto(ONE, candidates=False, **SMALL).to_dict()
    first = sweep.to_dict()
    n = len(only["points"])
    assert first["points"][:n] == only["points"]  # the winners, bit for bit
    assert first["settings"]["run_seeds"] == only["settings"]["run_seeds"]
    assert first["settings"]["candidates"] and not only["settings"]["candidates"]
    extra = first["points"][n:]
    assert extra and all(p["source"] == "candidate" and p["feasible"] for p in extra)
    assert len(first["non_dominated"]) > len(only["non_dominated"])


def test_sweep_with_enforced_requirements_combines_the_constraints() -> None:
    cfg = replace(ONE, requirements=replace(ONE.requirements, mode="enforce"))
    rep = pareto(cfg, controller="pid", **SMALL).to_dict()
    assert rep["settings"]["requirements_mode"] == "enforce"
    assert set(rep["points"][0]["gains"]) == {"kp", "ki", "kd"}
    for i in rep["non_dominated"]:
        p = rep["points"][i]
        assert p["violation"] == 0.0 and (p["eps"] is None or p["effort"] <= p["eps"])


def test_cli_json_and_figure(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cfg = tmp_path / "one.toml"
    cfg.write_text(TOML)
    png = tmp_path / "fig" / "curve.png"
    code, out, err = run_cli(
        capsys,
        *("pareto", "--config", str(cfg), "--points", "2", "--no-candidates", "--json"),
        *("--png", str(png)),
    )
    assert code == 0, err
    rep = json.loads(out)
    assert {"points", "non_dominated", "settings", "eps", "elapsed_s"} <= set(rep)
    assert rep["png"] == str(png) and png.stat().st_size > 1000
    assert len(rep["eps"]) == 2 and rep["budget"] == 20 and not rep["settings"]["candidates"]
    assert [p["source"] for p in rep["points"]] == ["winner"] * 4
    assert rep["evaluations"] == 4 * 20 and rep["settings"]["budget_rule"] == "per run"


@pytest.mark.parametrize(
    ("argv", "culprit"),
    [
        (["--points", "1"], "points = 1"),
        (["--budget", "5", "--population", "10"], "budget = 5"),
        (["--optimizer", "nope"], "nope"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], culprit: str
) -> None:
    code, out, err = run_cli(capsys, "pareto", "--logs", str(tmp_path), *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and culprit in err
    assert not list(tmp_path.iterdir())  # nothing written


def test_unconstrained_cost_end_is_the_plain_tuning_run(sweep: ParetoResult) -> None:
    seed = run_seeds(SMALL["seed"], SMALL["points"] + 2)[0]
    res = tune(ONE, budget=SMALL["budget"], population=SMALL["population"], seed=seed)
    assert sweep.points[0].gains == gains_to_dict(res.loop.law, res.best_gains)
    assert sweep.points[0].cost == res.cost


@pytest.mark.slow
def test_engineering_sweep_at_400_fes_finds_a_front() -> None:
    res = pareto(load_profile("engineering"), points=6, budget=400, seed=0)
    front = res.front()
    assert len({tuple(p.gains.values()) for p in front}) >= 4
    assert all(p.violation == 0.0 for p in front) and res.evaluations == 8 * 400
    cost = [p.cost for p in front]  # by increasing effort: J falls
    assert cost == sorted(cost, reverse=True) and front[0].effort < front[-1].effort
