"""One paired comparison of two optimizers' winners (seed by seed), feasibility first.

Seed ``i`` pairs the reference's winner ``r_i`` with the baseline's ``b_i``.
What is compared (the ``basis``) follows :class:`~toolbox.campaign.ranking.Rule`:

1. ``feasibility``: on some seed exactly one of the two winners is feasible.
   Then feasibility decides, never J: the paired feasible shares are compared
   by McNemar's exact test (the seeds where only the reference is feasible
   against those where only the baseline is; :func:`~toolbox.campaign.stats.sign_p`).
2. ``J``: both winners feasible on some seeds (and on every seed both or
   neither): J on those seeds. Seeds where neither is feasible are left out;
   they hold no design to compare.
3. ``violation`` or ``J``: no seed has a feasible winner: every pair is
   compared by what ranks infeasible designs (total violation when the
   requirements are enforced, J when they are only reported).

For 2 and 3 the per-seed improvement of the reference over the baseline is
``d_i = 100 (b_i - r_i) / b_i`` (% of the baseline's value; an infinite
violation counts as :data:`VIOLATION_CAP`), and two Wilcoxon signed-rank tests
run on it (exact over the sign flips for small n,
:func:`~toolbox.campaign.stats.signed_rank_p`): the difference test (two-sided,
``d`` centred on 0) and the equivalence test, two one-sided tests (TOST) of
``d + m > 0`` and ``d - m < 0`` with ``m = 100 margin`` %, whose p is the larger
of the two. :mod:`toolbox.campaign.verdicts` turns a family of them into labels.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from toolbox.campaign.ranking import Outcome, Rule
from toolbox.campaign.stats import sign_p, signed_rank_p

#: Stand-in for an infinite total violation in the paired tests (as the cost penalty).
VIOLATION_CAP = 1e6

FEASIBILITY = "feasibility"


@dataclass(frozen=True)
class Paired:
    """The raw outcome of one paired comparison (before the family's correction).

    Attributes
    ----------
    basis : str
        ``feasibility``, ``J`` or ``violation`` (module docstring).
    seeds : tuple of int
        Indices of the pairs the tests use (all pairs for ``feasibility``).
    feasible : tuple of int
        Feasible winners of the reference and of the baseline, over all pairs.
    discordant : tuple of int
        Seeds where only the reference, and only the baseline, is feasible.
    reference, baseline : tuple of float
        The basis quantity on the pairs used (empty for ``feasibility``).
    improvements : tuple of float
        ``d_i``, % (empty for ``feasibility``).
    p_difference : float
        Two-sided p of the difference test (sign test for ``feasibility``).
    p_equivalence : float or None
        TOST p (None for ``feasibility``: the winners differ in feasibility).
    """

    basis: str
    seeds: tuple[int, ...]
    feasible: tuple[int, int]
    discordant: tuple[int, int]
    reference: tuple[float, ...]
    baseline: tuple[float, ...]
    improvements: tuple[float, ...]
    p_difference: float
    p_equivalence: float | None

    @property
    def n(self) -> int:
        """Pairs the tests use."""
        return len(self.seeds)

    @property
    def direction(self) -> int:
        """+1 when the reference looks better, -1 worse, 0 neither (the sign of the
        discordant difference, or of the median improvement)."""
        if self.basis == FEASIBILITY:
            return int(np.sign(self.discordant[0] - self.discordant[1]))
        return int(np.sign(np.median(self.improvements))) if self.improvements else 0


def improvement(reference: np.ndarray, baseline: np.ndarray) -> np.ndarray:
    """Per-pair improvement ``100 (b - r) / b``, %; 0 where the two are equal."""
    r = np.minimum(np.asarray(reference, dtype=float), VIOLATION_CAP)
    b = np.minimum(np.asarray(baseline, dtype=float), VIOLATION_CAP)
    with np.errstate(divide="ignore", invalid="ignore"):
        d = 100.0 * (b - r) / b
    return np.where(r == b, 0.0, d)


def compare(
    reference: Sequence[Outcome], baseline: Sequence[Outcome], rule: Rule, margin: float
) -> Paired:
    """Compare two optimizers' winners paired by seed (the first ``n`` of each, ``n``
    the shorter); ``margin`` is the equivalence margin, a share (0.001 = 0.1 %)."""
    n = min(len(reference), len(baseline))
    ref, base = list(reference[:n]), list(baseline[:n])
    feasible = (sum(o.feasible for o in ref), sum(o.feasible for o in base))
    only_ref = sum(r.feasible and not b.feasible for r, b in zip(ref, base, strict=True))
    only_base = sum(b.feasible and not r.feasible for r, b in zip(ref, base, strict=True))
    if only_ref + only_base:
        return Paired(
            FEASIBILITY, tuple(range(n)), feasible, (only_ref, only_base), (), (), (),
            sign_p(only_ref, only_base), None,
        )  # fmt: skip
    both = tuple(i for i in range(n) if ref[i].feasible)
    seeds = both or tuple(range(n))
    basis = rule.quantity_name(bool(both))
    x = np.array([rule.quantity(ref[i]) for i in seeds])
    y = np.array([rule.quantity(base[i]) for i in seeds])
    d = improvement(x, y)
    shift = 100.0 * margin
    p_eq = max(signed_rank_p(d + shift, "greater"), signed_rank_p(d - shift, "less"))
    return Paired(
        basis, seeds, feasible, (0, 0), tuple(x.tolist()), tuple(y.tolist()),
        tuple(d.tolist()), signed_rank_p(d), p_eq,
    )  # fmt: skip
