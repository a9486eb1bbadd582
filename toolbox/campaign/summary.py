"""From stored task results to the comparison tables (per space, algorithm and set point).

Every ranking here is feasibility first (:mod:`toolbox.campaign.ranking`); the
comparisons are :func:`toolbox.campaign.comparison.family` rows.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from toolbox.campaign.comparison import Method, family, outcomes, ranking
from toolbox.campaign.fixed_target import feasible_best
from toolbox.campaign.ranking import Reader, held_out, in_sample, median_index, standing_summary
from toolbox.campaign.stats import describe, rank_correlation

#: The paper's section 6: SAR's RMSE improvement over each algorithm, %.
PAPER_CLAIMS: dict[str, float] = {"ga": 22.0, "ff": 31.0, "gwo": 15.0, "abc": 32.0, "gso": 21.0}

#: Points of the common FE grid of the convergence curves.
GRID_POINTS = 60


def _by_optimizer(rows: Sequence[dict[str, Any]], optimizers: Sequence[str]) -> dict[str, list]:
    """Rows grouped by optimizer, each group sorted by seed."""
    out: dict[str, list] = {name: [] for name in optimizers}
    for r in rows:
        out[r["task"]["optimizer"]].append(r)
    return {k: sorted(v, key=lambda r: r["task"]["seed"]) for k, v in out.items()}


def convergence(groups: dict[str, list], budget: int) -> dict[str, Any]:
    """Best-so-far J on a common FE grid: median and quartiles over seeds per optimizer
    (``inf`` where fewer runs than the quantile needs have a feasible best so far)."""
    first = max(r["history"]["fes"][0] for rows in groups.values() for r in rows)
    grid = np.unique(np.linspace(first, budget, GRID_POINTS).round().astype(int))
    curves: dict[str, Any] = {"fes": grid.tolist()}
    for name, rows in groups.items():
        Y = np.array([_on_grid(r["history"], grid) for r in rows])
        # order statistics where some runs are not feasible yet (no inf - inf)
        method: Literal["linear", "inverted_cdf"] = (
            "linear" if np.isfinite(Y).all() else "inverted_cdf"
        )
        q = np.percentile(Y, [25, 50, 75], axis=0, method=method)
        curves[name] = {"q25": q[0].tolist(), "median": q[1].tolist(), "q75": q[2].tolist()}
    return curves


def _on_grid(history: dict[str, list], grid: np.ndarray) -> np.ndarray:
    """Best-so-far cost after ``grid`` FEs (step function of the batch history), ``inf``
    while a constrained run's best so far is infeasible (its cost is not a design's)."""
    fes = np.asarray(history["fes"])
    idx = np.searchsorted(fes, grid, side="right") - 1
    return feasible_best(history)[np.clip(idx, 0, fes.size - 1)]


def space_summary(
    rows: Sequence[dict[str, Any]],
    optimizers: Sequence[str],
    budget: int,
    method: Method | None = None,
) -> dict[str, Any]:
    """Statistics, standings, comparisons, convergence and winners of one search space.

    ``method`` holds the ranking rule and the tests' settings. When the runs carry
    held-out scores, the same comparison on them is ``out_of_sample``
    (:func:`held_out_summary`).
    """
    method = method or Method()
    groups = _by_optimizer(rows, optimizers)
    space = rows[0]["task"]["space"]
    ref = "sar" if "sar" in groups else optimizers[0]
    algorithms = {
        name: {
            **_scores(v, in_sample, method),
            "median_gains": v[median_index(outcomes(v, in_sample), method.rule)]["best"],
            "elapsed_s": describe([r["elapsed_s"] for r in v]),
            **_deployability(v),
        }
        for name, v in groups.items()
    }
    out = {
        "scenarios": rows[0]["scenarios"],
        "reference": ref,
        "ranking": _rule_block(method, rows),
        "algorithms": algorithms,
        **_compare(groups, ref, in_sample, method, f"{space}/in sample", algorithms),
        "convergence": convergence(groups, budget),
    }
    if all("out_of_sample" in r for r in rows):
        out["out_of_sample"] = held_out_summary(groups, ref, method, space)
    return out


def _rule_block(method: Method, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """How the space's winners are ranked, in words and keys."""
    modes = sorted({str(r.get("requirements_mode")) for r in rows})
    return {
        "rule": method.rule.text,
        "infeasible_by": method.rule.infeasible_by,
        "requirements_mode": modes[0] if len(modes) == 1 else modes,
    }


def _compare(
    groups: dict[str, list],
    ref: str,
    reader: Reader,
    method: Method,
    label: str,
    algorithms: dict[str, Any],
) -> dict[str, Any]:
    """``order``, ``improvement`` (the reference against every other optimizer) and
    ``friedman``; each algorithm gets its ``mean_rank``."""
    rank = ranking(groups, reader, method, label)
    for name, r in rank["mean_ranks"].items():
        algorithms[name]["mean_rank"] = r
    others = {k: v for k, v in groups.items() if k != ref}
    claims = PAPER_CLAIMS if ref == "sar" else {}
    return {
        "order": rank["order"],
        "improvement": family(groups[ref], others, reader, method, claims),
        "friedman": rank["friedman"],
    }


def held_out_summary(
    groups: dict[str, list], ref: str, method: Method, space: str
) -> dict[str, Any]:
    """The comparison on every winner's out-of-sample score (fresh noise seeds and
    plants): feasibility, violation and J held out, ranked feasibility first.

    ``rank_correlation`` is Spearman's between the in-sample and out-of-sample
    costs of all runs; ``feasible_kept`` counts the winners feasible in sample
    that stay feasible held out.
    """
    first = groups[ref][0]["out_of_sample"]
    algorithms = {
        name: {**_scores(v, held_out, method), **_deployability(v, "out_of_sample")}
        for name, v in groups.items()
    }
    runs = [r for v in groups.values() for r in v]
    kept = [r["out_of_sample"]["feasible"] for r in runs if r["feasible"]]
    return {
        "label": "out of sample",
        "noise_seeds": first["noise_seeds"],
        "members": first["members"],
        "algorithms": algorithms,
        **_compare(groups, ref, held_out, method, f"{space}/out of sample", algorithms),
        "rank_correlation": rank_correlation(
            [r["cost"] for r in runs], [r["out_of_sample"]["cost"] for r in runs]
        ),
        "feasible_kept": {"in_sample": len(kept), "out_of_sample": int(sum(kept))},
    }


def _scores(rows: Sequence[dict[str, Any]], reader: Reader, method: Method) -> dict[str, Any]:
    """``J`` and ``setpoints`` (every winner, whatever its standing: a record, not a
    ranking), ``setpoints_feasible`` and ``setpoints_infeasible`` (per class, None
    when empty), ``runs`` of one optimizer's rows, and its standing
    (:func:`~toolbox.campaign.ranking.standing_summary`)."""
    got = outcomes(rows, reader)
    scenarios = rows[0]["scenarios"]
    ok = [o for o in got if o.feasible]
    bad = [o for o in got if not o.feasible]
    return {
        "J": describe([o.cost for o in got]),
        "setpoints": _setpoints(got, scenarios),
        "setpoints_feasible": _setpoints(ok, scenarios) if ok else None,
        "setpoints_infeasible": _setpoints(bad, scenarios) if bad else None,
        "runs": [o.cost for o in got],
        **standing_summary(got, method.rule),
    }


def _setpoints(got: Sequence[Any], scenarios: Sequence[str]) -> dict[str, Any]:
    """RMSE summary per set point of outcomes."""
    return {s: describe([o.rmse_deg[j] for o in got]) for j, s in enumerate(scenarios)}


def _deployability(rows: Sequence[dict[str, Any]], block: str | None = None) -> dict[str, Any]:
    """``deployable_runs`` and ``deployable_share`` (the winners' ``deployable`` as the
    tuning reports it, whatever it means there) and, when every winner has one,
    ``certificate``: per run its verdict (``certified``: bound <= epsilon), bound and
    plants, and the share certified."""
    src = [r[block] if block else r for r in rows]
    out: dict[str, Any] = {
        "deployable_runs": [bool(s.get("deployable")) for s in src],
        "deployable_share": float(np.mean([bool(s.get("deployable")) for s in src])),
    }
    got = [r.get("certificate") for r in rows]
    certs = [c for c in got if isinstance(c, dict)]
    if block is None and certs and len(certs) == len(got):
        verdicts = [_certified(c) for c in certs]
        out["certificate"] = {
            "certified": verdicts,
            "share": float(np.mean(verdicts)),
            "violation_rate_upper": [c.get("violation_rate_upper") for c in certs],
            "plants": [c.get("plants") for c in certs],
            "epsilon": certs[0].get("epsilon"),
            "confidence": certs[0].get("confidence"),
        }
    return out


def _certified(cert: dict[str, Any]) -> bool:
    """The certificate's own verdict: its bound at most epsilon (``certified``; a block
    without that key: ``violation_rate_upper <= epsilon``)."""
    if "certified" in cert:
        return bool(cert["certified"])
    return float(cert["violation_rate_upper"]) <= float(cert["epsilon"])
