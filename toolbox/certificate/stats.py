"""Binomial statistics of a certificate: the exact (Clopper-Pearson) upper bound.

N plants drawn independently from the ``[uncertainty]`` box, of which k violate
a requirement: k is binomial(N, p), p the probability that a random plant of
the box violates. The exact one-sided upper confidence bound on p at confidence
``c = 1 - beta`` (Clopper and Pearson 1934) is the p at which seeing at most k
violations has probability ``1 - c``::

    sum_{j <= k} C(N, j) p_u^j (1 - p_u)^(N - j) = 1 - c
    p_u = BetaInv(c; k + 1, N - k)          (k < N;  p_u = 1 for k = N)

With no violation it is ``p_u = 1 - (1 - c)^(1 / N)``, so the bound is at most
``epsilon`` exactly when ``N >= ln(1 - c) / ln(1 - epsilon)`` (90 plants for
``epsilon = 0.05``, ``c = 0.99``: ``p_u = 0.0499``).
"""

from __future__ import annotations

import math


def violation_rate_upper(violations: int, plants: int, confidence: float) -> float:
    """Clopper-Pearson upper bound on the violation probability, one-sided at ``confidence``.

    Parameters
    ----------
    violations : int
        Plants that violate, k (``0 <= k <= N``).
    plants : int
        Plants drawn, N (``>= 1``).
    confidence : float
        ``1 - beta``, in (0, 1).

    Returns
    -------
    float
        ``p_u`` with ``P(Binomial(N, p_u) <= k) = 1 - confidence``; 1 when ``k = N``.
    """
    if plants < 1 or not 0 <= violations <= plants:
        raise ValueError(f"violations = {violations} of plants = {plants}: need 0 <= k <= N")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r}: need 0 < confidence < 1")
    if violations == plants:
        return 1.0
    # scipy.special's inverse regularised incomplete beta function is what
    # scipy.stats.beta.ppf evaluates (the same values), without importing
    # scipy.stats (seconds); imported on use: the settings need only math.
    from scipy.special import betaincinv

    return float(betaincinv(violations + 1, plants - violations, confidence))


def minimum_plants(epsilon: float, confidence: float) -> int:
    """Smallest N whose bound with zero violations is at most ``epsilon``.

    ``N = ceil(ln(1 - confidence) / ln(1 - epsilon))``, checked against the exact
    bound (:func:`violation_rate_upper`) so that float rounding never gives one
    plant too few or too many.
    """
    if not (0.0 < epsilon < 1.0 and 0.0 < confidence < 1.0):
        raise ValueError(f"epsilon = {epsilon!r}, confidence = {confidence!r}: need both in (0, 1)")
    n = max(1, math.ceil(math.log1p(-confidence) / math.log1p(-epsilon)))
    while n > 1 and _zero_bound(n - 1, confidence) <= epsilon:
        n -= 1
    while _zero_bound(n, confidence) > epsilon:
        n += 1
    return n


def _zero_bound(plants: int, confidence: float) -> float:
    """``1 - (1 - confidence)^(1 / N)``: the bound with no violation."""
    return -math.expm1(math.log1p(-confidence) / plants)


def allowed_violations(plants: int, epsilon: float, confidence: float) -> int:
    """Largest k whose bound over ``plants`` is at most ``epsilon`` (-1: none, too few plants)."""
    k = -1
    while k + 1 < plants and violation_rate_upper(k + 1, plants, confidence) <= epsilon:
        k += 1
    return k


def pass_probability(plants: int, rate: float, epsilon: float, confidence: float) -> float:
    """Probability that a design violating with probability ``rate`` is certified on
    ``plants`` fresh plants: ``P(Binomial(N, rate) <= k_max)``, ``k_max`` =
    :func:`allowed_violations` (0 when N plants cannot certify at all)."""
    from scipy.stats import binom

    k = allowed_violations(plants, epsilon, confidence)
    return 0.0 if k < 0 else float(binom.cdf(k, plants, rate))


def plants_for_power(
    rate: float, epsilon: float, confidence: float, power: float, limit: int = 100_000
) -> int:
    """First N at which a design of violation probability ``rate`` is certified with
    probability at least ``power`` (:func:`pass_probability`; the sample size of a
    certificate whose verdict should not depend on its seed), searched upwards from
    :func:`minimum_plants` in steps of 2 % (the probability is not monotone in N, the
    allowed count being whole); 0 when no N up to ``limit`` reaches it."""
    n = minimum_plants(epsilon, confidence)
    while n <= limit:
        if pass_probability(n, rate, epsilon, confidence) >= power:
            return n
        n += max(1, n // 50)
    return 0
