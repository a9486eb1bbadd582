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
    """Best-so-far J vs FEs, as the excess over the best final J of any run (log scale):
    median over seeds, band between the quartiles."""
    conv = summ["convergence"]
    floor = min(a["J"]["min"] for a in summ["algorithms"].values())
    fig = Figure(figsize=(6.4, 3.8))
    ax = fig.subplots()
    for name in summ["algorithms"]:
        c = {k: np.asarray(v) - floor + EPS for k, v in conv[name].items()}
        ax.plot(conv["fes"], c["median"], label=name.upper(), lw=1.4)
        ax.fill_between(conv["fes"], c["q25"], c["q75"], alpha=0.2)
    ax.set_xlabel("function evaluations")
    ax.set_ylabel(f"best J so far - {floor:.6f}, deg")
    ax.set_yscale("log")
    ax.set_title(f"Convergence, {space} space (median, quartile band)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(ncols=3, fontsize=8)
    return _save(fig, path)


def spread_plot(tuning: dict[str, Any], path: Path) -> Path:
    """Box plots of the final J of every run, per space and optimizer."""
    spaces = list(tuning)
    fig = Figure(figsize=(3.6 * len(spaces), 3.6))
    axes = fig.subplots(1, len(spaces), squeeze=False)
    for ax, space in zip(axes[0], spaces, strict=True):
        algs = tuning[space]["algorithms"]
        ax.boxplot([a["runs"] for a in algs.values()], tick_labels=[n.upper() for n in algs])
        ax.set_title(f"{space} space")
        ax.set_ylabel("final J, deg")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False)
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    """Save and close ``fig`` at :data:`DPI`."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path
