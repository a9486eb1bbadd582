"""Result of a trade-off sweep: its points, the non-dominated filter, JSON, table, figure.

The sweep itself is :func:`toolbox.tuning.pareto.pareto`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: The effort metric (deg/s); a design's effort is its worst over the scenarios x plants.
EFFORT = "rudder_rate_rms_deg_s"


def non_dominated(objectives: ArrayLike, chunk: int = 1024) -> NDArray[np.int64]:
    """Indices of the non-dominated rows of ``objectives`` (N, K), every column minimised.

    Row ``j`` dominates row ``i`` when it is no worse in every column and better
    in one; equal rows do not dominate each other (both are kept). Rows with a
    NaN are never kept. O(N^2 K), in blocks of ``chunk`` rows.
    """
    F = np.asarray(objectives, dtype=float)
    if F.ndim != 2:
        raise ValueError(f"objectives must have shape (N, K), got {F.shape}")
    valid = ~np.isnan(F).any(axis=1)
    G = F[valid]
    keep = np.ones(len(G), dtype=bool)
    for start in range(0, len(G), chunk):
        block = G[start : start + chunk, None, :]
        dominated = (G[None] <= block).all(axis=-1) & (G[None] < block).any(axis=-1)
        keep[start : start + chunk] = ~dominated.any(axis=1)
    return np.flatnonzero(valid)[keep]


@dataclass(frozen=True)
class ParetoPoint:
    """One design of the sweep: a run's winner or a feasible evaluated candidate.

    ``run``, ``kind`` and ``seed`` name the run that evaluated it. ``cost`` is ``J``
    (deg), ``mean_rmse_deg`` the mean RMSE over the set points and members,
    ``effort`` the worst RMS rudder rate (deg/s), ``eps`` the effort limit it is
    judged by (a winner: its run's; None: free, as for every candidate),
    ``violation`` the total violation of the enforced requirements and that limit.
    """

    run: int
    kind: str
    source: str
    seed: int
    eps: float | None
    cost: float
    mean_rmse_deg: float
    effort: float
    violation: float
    gains: dict[str, float]

    @property
    def feasible(self) -> bool:
        """Meets the run's constraint (enforced requirements and the effort limit)."""
        return self.violation == 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-able: every field plus ``feasible``."""
        keys = ("run", "kind", "source", "seed", "eps", "cost", "mean_rmse_deg", "effort")
        out = {k: getattr(self, k) for k in keys}
        return {**out, "violation": self.violation, "feasible": self.feasible, "gains": self.gains}


@dataclass(frozen=True)
class ParetoResult:
    """Outcome of :func:`pareto`: the points, the non-dominated ones and the settings.

    ``points`` holds the winners of the runs (run order), then, with
    ``candidates=True``, the evaluated candidates on the front; ``non_dominated``
    indexes ``points``; ``eps`` the effort limits of the ``eps`` runs (run order);
    ``budget`` is per run and ``evaluations`` the FEs of all runs; ``elapsed_s``
    the wall time, s.
    """

    controller: str
    optimizer: str
    space: str
    seed: int
    budget: int
    population: int
    backend: str
    settings: dict[str, Any]
    eps: tuple[float, ...]
    points: tuple[ParetoPoint, ...]
    non_dominated: tuple[int, ...]
    evaluations: int
    elapsed_s: float

    def front(self) -> list[ParetoPoint]:
        """The non-dominated points, by increasing effort."""
        return sorted((self.points[i] for i in self.non_dominated), key=lambda p: p.effort)

    @property
    def note(self) -> str | None:
        """Why the front is empty (no feasible point), else None."""
        if self.non_dominated:
            return None
        return (
            "no point meets its run's constraint (the enforced requirements and its effort "
            "limit), so the front is empty; see each point's violation, raise the budget or "
            'relax [requirements] (mode = "report" sweeps without them)'
        )

    def to_dict(self) -> dict[str, Any]:
        """What ``sosmc pareto --json`` prints (without the figure's path)."""
        return {
            "controller": self.controller,
            "optimizer": self.optimizer,
            "space": self.space,
            "seed": self.seed,
            "budget": self.budget,
            "population": self.population,
            "backend": self.backend,
            "settings": self.settings,
            "eps": list(self.eps),
            "points": [p.to_dict() for p in self.points],
            "non_dominated": list(self.non_dominated),
            "note": self.note,
            "evaluations": self.evaluations,
            "elapsed_s": self.elapsed_s,
        }

    def to_frame(self) -> Any:
        """pandas: one row per point (``gain_<name>`` columns), ``non_dominated`` flag."""
        import pandas as pd

        rows = []
        for i, p in enumerate(self.points):
            d = {k: v for k, v in p.to_dict().items() if k != "gains"}
            gains = {f"gain_{k}": v for k, v in p.gains.items()}
            rows.append({**d, **gains, "non_dominated": i in self.non_dominated})
        return pd.DataFrame(rows)

    def plot(self, path: str | Path) -> Path:
        """Save a PNG of every point and the front (effort against cost); returns the path."""
        from matplotlib.figure import Figure

        path = Path(path)
        fig = Figure(figsize=(7, 5))
        ax = fig.subplots()
        groups = (
            ("candidate on the front", ".", lambda p: p.source == "candidate"),
            ("run winner", "o", lambda p: p.source == "winner" and p.feasible),
            ("infeasible winner", "x", lambda p: p.source == "winner" and not p.feasible),
        )
        for label, marker, chosen in groups:
            pts = [p for p in self.points if chosen(p)]
            if pts:
                ax.plot([p.effort for p in pts], [p.cost for p in pts], marker, ls="", label=label)
        front = self.front()
        ax.plot([p.effort for p in front], [p.cost for p in front], "-", color="k", label="front")
        for eps in self.eps:
            ax.axvline(eps, color="grey", lw=0.5, ls=":")
        ax.set_xlabel("rudder effort: worst RMS rudder rate, deg/s (dotted: eps)")
        st = self.settings
        where = (
            f"{st['aggregate']} over {st['members']} plants" if st["members"] else "nominal plant"
        )
        ax.set_ylabel(f"cost J ({where}), deg")
        runs = self.evaluations // self.budget
        ax.set_title(
            f"{self.controller} tuned by {self.optimizer}: {runs} warm-started runs "
            f"x {self.budget} FEs"
        )
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        return path


def select(points: Sequence[ParetoPoint]) -> tuple[list[ParetoPoint], tuple[int, ...]]:
    """The winners and the non-dominated candidates, and the indices of the front.

    A candidate with the same gains as an earlier feasible point (a winner, or a
    design evaluated twice) is dropped first; the front is taken over the
    feasible points, on (effort, cost).
    """
    seen: set[tuple[float, ...]] = set()
    unique = []
    for p in points:
        key = tuple(p.gains.values())
        if p.source == "winner" or key not in seen:
            unique.append(p)
        if p.feasible:
            seen.add(key)
    objectives = [(p.effort, p.cost) if p.feasible else (np.nan, np.nan) for p in unique]
    front = set(non_dominated(objectives).tolist())
    keep = [i for i, p in enumerate(unique) if p.source == "winner" or i in front]
    return [unique[i] for i in keep], tuple(j for j, i in enumerate(keep) if i in front)
