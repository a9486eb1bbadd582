"""PNG figures of a campaign: convergence and RMSE spread.

Built with matplotlib's object API (no pyplot), so the backend is left alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

DPI = 100
#: Added to the excess cost so that the best run stays on a log axis, deg.
EPS = 1e-7


def convergence_plot(space: str, summ: dict[str, Any], path: Path) -> Path:
    """Best-so-far J vs FEs, as the excess over the lowest quartile reached (log scale):
    median over seeds, band between the quartiles; a curve shows only where enough
    runs have a feasible best so far (an infeasible best's J is not a design's)."""
    conv = summ["convergence"]
    finite = [v for name in summ["algorithms"] for v in conv[name]["q25"] if np.isfinite(v)]
    fig = Figure(figsize=(6.4, 3.8))
    ax = fig.subplots()
    ax.set_xlabel("function evaluations")
    ax.set_title(f"Convergence, {space} space (median, quartile band)")
    if not finite:
        ax.text(0.5, 0.5, "no run has a feasible best so far", ha="center",
                transform=ax.transAxes)  # fmt: skip
        return _save(fig, path)
    floor = min(finite)
    for name in summ["algorithms"]:
        c = {k: np.asarray(v) - floor + EPS for k, v in conv[name].items()}
        ax.plot(conv["fes"], c["median"], label=name.upper(), lw=1.4)
        ax.fill_between(conv["fes"], c["q25"], c["q75"], alpha=0.2)
    ax.set_ylabel(f"best J so far - {floor:.6f}, deg")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(ncols=3, fontsize=8)
    return _save(fig, path)


def spread_plot(tuning: dict[str, Any], path: Path) -> Path:
    """The final J of every run, per space and optimizer (best mean rank left): feasible
    winners as dots, infeasible ones as crosses (two classes, never one box)."""
    spaces = list(tuning)
    fig = Figure(figsize=(3.6 * len(spaces), 3.6))
    axes = fig.subplots(1, len(spaces), squeeze=False)
    for ax, space in zip(axes[0], spaces, strict=True):
        summ = tuning[space]
        for i, name in enumerate(summ["order"]):
            a = summ["algorithms"][name]
            ok = np.asarray(a["feasible_runs"], dtype=bool)
            J = np.asarray(a["runs"], dtype=float)
            x = np.full(J.size, i + 1.0)
            ax.scatter(x[ok], J[ok], marker="o", color="C0", s=18,
                       label="feasible" if i == 0 else None)  # fmt: skip
            ax.scatter(x[~ok], J[~ok], marker="x", color="C3", s=18,
                       label="infeasible" if i == 0 else None)  # fmt: skip
        ax.set_xticks(range(1, len(summ["order"]) + 1), [n.upper() for n in summ["order"]])
        ax.set_title(f"{space} space")
        ax.set_ylabel("final J, deg")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.legend(fontsize=7)
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    """Save and close ``fig`` at :data:`DPI`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path
