"""Statistics of the comparison: summaries, Friedman (exact or permutation), signed-rank
and sign tests, Holm's correction."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats


def describe(values: ArrayLike) -> dict[str, float]:
    """Mean, sample standard deviation (ddof 1; 0 for one value), median, min, max."""
    x = np.asarray(values, dtype=float)
    with np.errstate(invalid="ignore"):  # an infinite violation: std NaN, not a warning
        std = float(np.std(x, ddof=1)) if x.size > 1 else 0.0
    return {
        "mean": float(np.mean(x)),
        "std": std,
        "median": float(np.median(x)),
        "min": float(np.min(x)),
        "max": float(np.max(x)),
        "n": int(x.size),
    }


def improvement_pct(reference: float, other: float) -> float:
    """How much lower ``reference`` is than ``other``, in % of ``other``: ``100 (o - r) / o``.

    This is the paper's "SAR is x % better than GA" with ``reference`` = SAR's
    and ``other`` = GA's mean RMSE.
    """
    return 100.0 * (other - reference) / other if other != 0 else float("nan")


def holm(p_values: ArrayLike) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error rate), same order as given.

    ``p_adj_(i) = max_{j <= i} min(1, (m - j + 1) p_(j))`` over the ascending
    order ``p_(1) <= ... <= p_(m)``.
    """
    p = np.asarray(p_values, dtype=float)
    m = p.size
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(scaled)
    return adjusted


#: Non-zero paired differences up to which a signed-rank p is exact (scipy's exact
#: distribution; without ties).
EXACT_PAIRS = 50
#: ... and up to which it is exact over every sign flip (2^n) when ranks tie.
TIED_EXACT_PAIRS = 10


def friedman(
    ranks: ArrayLike,
    rng: np.random.Generator | None = None,
    permutations: int = 9999,
    exact_limit: int = 1_000_000,
) -> dict[str, Any]:
    """Friedman test over algorithms (columns), blocks = rows (seeds), on given ranks.

    ``ranks`` are the ranks within each block (1 = best; ties as mid-ranks), e.g.
    :meth:`toolbox.campaign.ranking.Rule.block_ranks`. The p-value is a
    permutation p of ``sum_j R_j^2`` (``R_j`` the rank sum of column j), under the
    null that every assignment of a block's ranks to the columns is equally
    likely: exact, over all ``(k!)^n`` assignments (:func:`exact_rank_sum_tail`,
    which enumerates ``(k!)^(n-1)`` of them), when ``(k!)^(n-1) <= exact_limit``,
    else scipy's ``permutation_test`` with ``permutations`` random assignments
    drawn from ``rng`` (``p = (1 + hits) / (1 + permutations)``). Ties within a block
    stay ties (the permutations move the block's mid-ranks), so the test is exact
    with ties as well.

    Returns
    -------
    dict
        ``statistic`` (chi^2 with the tie correction, scipy's), ``p_value`` (the
        permutation p), ``p_asymptotic`` (chi^2 with k - 1 degrees of freedom),
        ``method`` (``exact`` or ``permutation``), ``permutations`` (assignments
        counted) and ``mean_ranks``; the tests are None when fewer than 3 columns
        or 2 rows, or when every block is tied (no information). Non-finite
        input is an error.
    """
    R = np.asarray(ranks, dtype=float)
    if not np.isfinite(R).all():
        raise ValueError("friedman: ranks must be finite")
    out: dict[str, Any] = {
        "statistic": None,
        "p_value": None,
        "p_asymptotic": None,
        "method": None,
        "permutations": None,
        "mean_ranks": R.mean(axis=0).tolist(),
    }
    n, k = R.shape
    if k < 3 or n < 2 or bool(np.all(np.ptp(R, axis=1) == 0)):
        return out
    chi2 = stats.friedmanchisquare(*R.T)
    exact = math.factorial(k) ** (n - 1) <= exact_limit
    if exact:
        p = exact_rank_sum_tail(R)
    elif rng is None:
        raise ValueError("friedman: a random generator is needed above the exact limit")
    else:
        p = stats.permutation_test(
            tuple(R.T),
            _rank_sum_squares,
            permutation_type="samples",
            vectorized=True,
            alternative="greater",
            n_resamples=permutations,
            batch=100_000,
            rng=rng,
        ).pvalue
    out.update(
        statistic=float(chi2.statistic),
        p_value=float(p),
        p_asymptotic=float(chi2.pvalue),
        method="exact" if exact else "permutation",
        permutations=int(math.factorial(k) ** n if exact else permutations),
    )
    return out


def exact_rank_sum_tail(ranks: ArrayLike) -> float:
    """``P(sum_j R_j^2 >= observed)`` over every assignment of each block's ranks to the
    columns (rows: blocks, columns: algorithms; mid-ranks allowed), enumerated exactly.

    The statistic does not change when the columns are relabelled, so the first
    block can stay as it is: the other blocks' ``(k!)^(n-1)`` assignments give the
    same distribution as all ``(k!)^n`` (scipy's ``permutation_test`` enumerates
    every one, k! = 720 times the work for six algorithms). Equal rank-sum vectors
    are merged after each block, so the work grows with the distinct sums.
    """
    twice = np.rint(2.0 * np.asarray(ranks, dtype=float)).astype(np.int64)  # mid-ranks: k/2
    k = twice.shape[1]
    order = np.array(list(itertools.permutations(range(k))))
    sums, counts = twice[:1], np.ones(1)
    for i, row in enumerate(twice[1:], start=2):
        sums = (sums[:, None, :] + row[order][None, :, :]).reshape(-1, k)
        counts = np.repeat(counts, len(order))
        if i < len(twice):  # merge equal sums before the next block (not after the last)
            sums, inverse = np.unique(sums, axis=0, return_inverse=True)
            # numpy's stub types bincount as intp; with weights it returns float64
            counts = np.bincount(inverse.reshape(-1), weights=counts)  # type: ignore[assignment]
    observed = int((twice.sum(axis=0) ** 2).sum())
    return float(counts[(sums**2).sum(axis=1) >= observed].sum() / counts.sum())


def _rank_sum_squares(*columns: np.ndarray, axis: int = -1) -> np.ndarray:
    """``sum_j R_j^2`` of rank columns (each (..., n)): monotone in Friedman's chi^2
    for a fixed tie pattern."""
    return (np.stack(columns).sum(axis=axis) ** 2).sum(axis=0)


def signed_rank_p(d: ArrayLike, alternative: str = "two-sided") -> float:
    """Wilcoxon signed-rank p-value of paired differences ``d`` (zeros dropped).

    Exact for n non-zero differences: scipy's exact distribution when no two
    ``|d|`` tie (n <= :data:`EXACT_PAIRS`), the distribution over all ``2^n`` sign
    flips when some tie (n <= :data:`TIED_EXACT_PAIRS`; scipy's permutation
    method, exact at that many resamples); scipy's normal approximation with
    the tie correction beyond. 1 when every difference is 0. ``alternative`` as
    in :func:`scipy.stats.wilcoxon` (``greater``: the differences tend to be
    positive).
    """
    x = np.asarray(d, dtype=float)
    x = x[x != 0]
    if x.size == 0:
        return 1.0
    if x.size == 1:  # the two sign flips of one difference
        hit = {"greater": x[0] > 0, "less": x[0] < 0}.get(alternative, True)
        return 0.5 if hit and alternative != "two-sided" else 1.0
    tied = np.unique(np.abs(x)).size < x.size
    method: Any = "approx"
    if x.size <= EXACT_PAIRS and not tied:
        method = "exact"
    elif x.size <= TIED_EXACT_PAIRS:
        method = stats.PermutationMethod(n_resamples=2**x.size)
    return float(stats.wilcoxon(x, alternative=alternative, method=method).pvalue)


def sign_p(wins: int, losses: int) -> float:
    """Exact two-sided p of ``wins`` against ``losses`` discordant pairs (McNemar's
    exact test: binomial with p = 1/2); 1 without a discordant pair."""
    if wins + losses == 0:
        return 1.0
    return float(stats.binomtest(wins, wins + losses, 0.5).pvalue)


def min_attainable_p(n_pairs: int, comparisons: int = 1, sides: int = 2) -> float:
    """Smallest Holm-adjusted p-value an exact paired test on ``n_pairs`` can reach.

    The exact signed-rank and sign tests are most extreme when every pair goes
    the same way: ``p = sides / 2**n`` (two-sided: 2, one-sided: 1). Holm's
    step-down multiplies the smallest p of a family of ``comparisons`` tests by
    their number, so no test of the family gets below
    ``min(1, comparisons * sides * 2**-n)`` (1 for no pair).
    """
    if n_pairs < 1:
        return 1.0
    return float(min(1.0, comparisons * sides * 2.0 ** (-n_pairs)))


def rank_correlation(a: ArrayLike, b: ArrayLike) -> float | None:
    """Spearman's rank correlation of paired values; None when fewer than 3 pairs or
    either side is constant."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(stats.spearmanr(x, y).statistic)
