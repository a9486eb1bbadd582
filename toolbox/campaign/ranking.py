"""Feasibility first: how the campaign orders winners, runs and optimizers.

A winner is an :class:`Outcome`: its cost J, whether it meets every
``[requirements]`` limit (``feasible``) and its total normalised violation of
them. Every ranking of the campaign uses one :class:`Rule`:

1. a feasible design ranks above an infeasible one, whatever their J;
2. two infeasible designs compare by total violation (``by_violation``, the
   optimizers' own rule when the requirements are enforced) or by J (when the
   requirements are only reported: the optimizers were asked for J alone, so the
   paper's comparison stays a comparison of J);
3. two feasible designs compare by J.

J is therefore never compared between a feasible and an infeasible design.
``[campaign] infeasible_rank`` chooses rule 2 (``auto``: by violation exactly
when ``[requirements] mode = "enforce"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats

from toolbox.campaign.stats import describe

#: A row's outcome: a stored task result to an :class:`Outcome`.
Reader = Callable[[dict[str, Any]], "Outcome"]


@dataclass(frozen=True)
class Outcome:
    """One winner under the requirements.

    Attributes
    ----------
    cost : float
        J, deg.
    feasible : bool
        Every requirement met (on the data the outcome is about).
    violation : float
        Total normalised violation, >= 0 (0 when feasible; ``inf`` when a metric
        could not be measured).
    rmse_deg : tuple of float
        RMSE per set point, deg (the terms of J; may be empty).
    """

    cost: float
    feasible: bool
    violation: float
    rmse_deg: tuple[float, ...] = ()


def _number(value: Any) -> float:
    """A stored float (``"inf"`` as JSON writes an infinity; None as NaN)."""
    return math.nan if value is None else float(value)


def in_sample(row: dict[str, Any]) -> Outcome:
    """The tuning outcome of a stored task result (J and standing in sample)."""
    return Outcome(
        float(row["cost"]), bool(row["feasible"]), _number(row["violation"]),
        tuple(row["rmse_deg"]),
    )  # fmt: skip


def held_out(row: dict[str, Any]) -> Outcome:
    """The out-of-sample outcome of a stored task result."""
    o = row["out_of_sample"]
    return Outcome(
        float(o["cost"]), bool(o["feasible"]), _number(o["violation"]), tuple(o["rmse_deg"])
    )


@dataclass(frozen=True)
class Rule:
    """The feasibility-first order (see the module docstring).

    Attributes
    ----------
    by_violation : bool
        Infeasible designs compare by total violation (else by J).
    """

    by_violation: bool = True

    @property
    def infeasible_by(self) -> str:
        """``violation`` or ``cost``: what orders two infeasible designs."""
        return "violation" if self.by_violation else "cost"

    @property
    def text(self) -> str:
        """The rule in words."""
        tail = "total violation" if self.by_violation else "J"
        return f"feasible before infeasible; feasible by J, infeasible by {tail}"

    def key(self, o: Outcome) -> tuple[int, float, float]:
        """Sort key, smaller is better: (infeasible, violation or 0, J)."""
        if o.feasible:
            return (0, 0.0, o.cost)
        return (1, o.violation if self.by_violation else 0.0, o.cost)

    def quantity(self, o: Outcome) -> float:
        """What ranks ``o`` inside its class: J, or the violation of an infeasible
        design under ``by_violation``."""
        return o.violation if (self.by_violation and not o.feasible) else o.cost

    def quantity_name(self, feasible: bool) -> str:
        """``J`` or ``violation``: the quantity of a class."""
        return "violation" if (self.by_violation and not feasible) else "J"

    def order(self, outcomes: Sequence[Outcome]) -> list[int]:
        """Indices of ``outcomes`` best first (stable: equal keys keep their order)."""
        return sorted(range(len(outcomes)), key=lambda i: self.key(outcomes[i]))

    def ranks(self, outcomes: Sequence[Outcome]) -> NDArray[np.float64]:
        """Ranks of ``outcomes`` (1 = best; equal keys share the mid-rank)."""
        keys = np.array([self.key(o) for o in outcomes], dtype=float)
        _, dense = np.unique(keys, axis=0, return_inverse=True)
        return stats.rankdata(dense.reshape(-1))

    def block_ranks(self, table: Sequence[Sequence[Outcome]]) -> NDArray[np.float64]:
        """Ranks within each block (row: one seed, column: one optimizer), (n, k)."""
        return np.array([self.ranks(row) for row in table], dtype=float).reshape(len(table), -1)


def median_index(outcomes: Sequence[Outcome], rule: Rule) -> int:
    """Index of the median outcome by ``rule`` (the lower middle for an even count)."""
    order = rule.order(outcomes)
    return order[(len(order) - 1) // 2]


def standing_summary(outcomes: Sequence[Outcome], rule: Rule) -> dict[str, Any]:
    """Feasible share, J of the feasible winners and the infeasible ones' ranking quantity.

    Returns
    -------
    dict
        ``n``, ``feasible`` (count), ``feasible_share``, ``feasible_runs`` (bool per
        run), ``violations`` (per run), ``J_feasible`` (summary of J over the
        feasible winners; None when there is none, and ``note`` says so),
        ``infeasible`` (None when every winner is feasible, else ``by`` (``J`` or
        ``violation``) and the summary of that quantity over the infeasible
        winners).
    """
    ok = [o for o in outcomes if o.feasible]
    bad = [o for o in outcomes if not o.feasible]
    out: dict[str, Any] = {
        "n": len(outcomes),
        "feasible": len(ok),
        "feasible_share": len(ok) / len(outcomes) if outcomes else math.nan,
        "feasible_runs": [o.feasible for o in outcomes],
        "violations": [o.violation for o in outcomes],
        "J_feasible": describe([o.cost for o in ok]) if ok else None,
        "infeasible": None,
    }
    if not ok:
        out["note"] = f"no feasible winner (0 of {len(outcomes)})"
    if bad:
        name = rule.quantity_name(False)
        out["infeasible"] = {"by": name, name: describe([rule.quantity(o) for o in bad])}
    return out
