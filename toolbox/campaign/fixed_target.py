"""Fixed-target measure: how many FEs each run needs to come close to the best cost.

The target of a space is ``J* (1 + tolerance)`` with ``J*`` the best cost any
run of that space found (optimizers and baselines alike; with requirements
enforced, only costs of feasible best-so-far points count) and ``tolerance`` a
share of J (default 0.1 %). A run's hitting time is the first FE count of its
stored history (best-so-far per batch) at or below the target. Per optimizer
the expected running time ``ERT = (sum of FEs of every run, a run that never
hits counting its whole budget) / hits`` (infinite without a hit) combines
speed and success in one number.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Default tolerance of the target, a share of the best J.
TOLERANCE = 0.001


def feasible_best(history: dict[str, list[float]]) -> NDArray[np.float64]:
    """Best-so-far J per batch, ``inf`` where the best so far is infeasible (a
    constrained run's ``violation`` > 0: its cost is not a cost of the problem)."""
    best = np.asarray(history["best"], dtype=float)
    if "violation" in history:
        best = np.where(np.asarray(history["violation"], dtype=float) > 0.0, np.inf, best)
    return best


def hitting_fes(history: dict[str, list[float]], target: float) -> int | None:
    """First FE count whose feasible best-so-far J is at or below ``target``; None if never."""
    best = feasible_best(history)
    hit = np.flatnonzero(np.isfinite(best) & (best <= target))
    return int(history["fes"][hit[0]]) if hit.size else None


def fixed_target(
    rows: Sequence[dict[str, Any]], names: Sequence[str], tolerance: float = TOLERANCE
) -> dict[str, Any]:
    """The fixed-target table of one space's runs.

    Returns
    -------
    dict
        ``target`` (J), ``best`` (J*), ``tolerance`` and ``algorithms``: per name
        ``hits``, ``runs``, ``fes`` (per run by seed, None when missed),
        ``median_fes`` (of the hits, None without) and ``ert`` (FEs, None when no
        run hit).
    """
    best = float(min(feasible_best(r["history"]).min() for r in rows))
    target = best * (1.0 + tolerance) if best >= 0 else best * (1.0 - tolerance)
    algorithms: dict[str, Any] = {}
    for name in names:
        mine = sorted(
            (r for r in rows if r["task"]["optimizer"] == name), key=lambda r: r["task"]["seed"]
        )
        fes = [hitting_fes(r["history"], target) for r in mine]
        spent = [f if f is not None else r["evaluations"] for f, r in zip(fes, mine, strict=True)]
        hits = [f for f in fes if f is not None]
        algorithms[name] = {
            "hits": len(hits),
            "runs": len(mine),
            "fes": fes,
            "median_fes": float(np.median(hits)) if hits else None,
            "ert": float(sum(spent) / len(hits)) if hits else None,
        }
    return {"best": best, "target": target, "tolerance": tolerance, "algorithms": algorithms}
