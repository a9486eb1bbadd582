"""Labels of a family of paired comparisons: equivalence, difference, power.

A family is one reference compared with m others, each a
:class:`~toolbox.campaign.paired.Paired` on its own basis (feasibility, J or
violation). Holm's step-down corrects the family's difference p-values (m
tests) and, separately, its equivalence p-values (the m_eq comparisons that
have one). Each comparison then gets exactly one of :data:`LABELS`, in this
order:

1. ``insufficient seeds``: no outcome of the exact tests at this number of
   pairs n could reach alpha after Holm: the difference floor ``m 2^(1-n)`` and
   the equivalence floor ``m_eq 2^-n`` (:func:`~toolbox.campaign.stats.min_attainable_p`)
   are both at least alpha;
2. ``equivalent``: the TOST rejects both one-sided nulls: the improvement lies
   inside +-margin (a difference inside the margin is practically none, even
   when the difference test finds it);
3. ``better`` / ``worse``: the difference test is significant, in the
   direction of the reference's median improvement (or of its extra feasible
   winners);
4. ``inconclusive``: the tests could have decided and did not.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from toolbox.campaign.paired import Paired
from toolbox.campaign.stats import holm, min_attainable_p

#: Family-wise significance level of the pairwise tests.
ALPHA = 0.05

BETTER, WORSE, EQUIVALENT = "better", "worse", "equivalent"
INCONCLUSIVE, INSUFFICIENT = "inconclusive", "insufficient seeds"
#: Every label a comparison can have.
LABELS = (BETTER, WORSE, EQUIVALENT, INCONCLUSIVE, INSUFFICIENT)


def decide_family(family: Mapping[str, Paired], alpha: float = ALPHA) -> dict[str, dict[str, Any]]:
    """Holm-adjusted p-values, floors and the label of every comparison of a family.

    Returns
    -------
    dict
        Per name: ``p_difference``, ``p_holm`` (its Holm-adjusted value),
        ``p_equivalence``, ``p_equivalence_holm`` (None without a TOST),
        ``min_p`` (the smallest Holm-adjusted p any outcome could reach: the
        lower floor), ``significant`` (difference test), ``equivalent`` (TOST)
        and ``decision``.
    """
    names = list(family)
    diff = dict(zip(names, holm([family[k].p_difference for k in names]), strict=True))
    eq_p = {k: p for k in names if (p := family[k].p_equivalence) is not None}
    eq_names = list(eq_p)
    eq = dict(zip(eq_names, holm(list(eq_p.values())), strict=True))
    out: dict[str, dict[str, Any]] = {}
    for k in names:
        c = family[k]
        floor = min_attainable_p(c.n, len(names), sides=2)
        if k in eq:
            floor = min(floor, min_attainable_p(c.n, len(eq_names), sides=1))
        p_eq = float(eq[k]) if k in eq else None
        out[k] = {
            "p_difference": c.p_difference,
            "p_holm": float(diff[k]),
            "p_equivalence": c.p_equivalence,
            "p_equivalence_holm": p_eq,
            "min_p": floor,
            "significant": bool(diff[k] < alpha),
            "equivalent": bool(p_eq is not None and p_eq < alpha),
            "decision": label(c, float(diff[k]), p_eq, floor, alpha),
        }
    return out


def label(c: Paired, p_holm: float, p_eq_holm: float | None, floor: float, alpha: float) -> str:
    """The label of one comparison (see the module docstring)."""
    if floor >= alpha:
        return INSUFFICIENT
    if p_eq_holm is not None and p_eq_holm < alpha:
        return EQUIVALENT
    if p_holm < alpha and c.direction != 0:
        return BETTER if c.direction > 0 else WORSE
    return INCONCLUSIVE


def claim_held(decision: str, basis: str, improvement: float | None, claimed: float) -> bool | None:
    """Whether the paper's claim (the reference better by ``claimed`` % in J) holds.

    True: better in J by at least half the claim; False: decided otherwise in J
    (worse, equivalent, or better by less than half); None: not decided in J
    (inconclusive, insufficient seeds, or a comparison on feasibility or
    violation, which says nothing about the claim's RMSE).
    """
    if decision in (INCONCLUSIVE, INSUFFICIENT) or basis != "J" or improvement is None:
        return None
    return bool(decision == BETTER and improvement >= claimed / 2)
