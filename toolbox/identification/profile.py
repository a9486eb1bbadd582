"""Profile-likelihood intervals: where the re-minimised cost rises by the chi-square quantile.

For parameter ``i`` the profile cost ``P(theta_i)`` is the output-error cost
minimised over every other free quantity (the other hull terms and servo, each
trial's initial state and speed offset) with ``theta_i`` held. With white
Gaussian noise the cost is ``-2 log L`` up to constants, so
``(P(theta_i) - C_min) / s^2`` is asymptotically chi-square with one degree of
freedom and the ``level`` interval is

    { theta_i : P(theta_i) - C_min <= chi2_1(level) s^2 }

(``s^2`` the residual variance, as in the Wald covariance of :mod:`.stats`). For
a model linear in its parameters it is exactly the Wald interval
``theta +- z sd``; where the model is not (a weakly determined, strongly
correlated group, such as the sway terms on short trials) it follows the cost's
real shape, wider on the side where the cost rises slowly.

Each end is a secant search on the signed root
``rho(t) = sqrt((P(theta_hat + t) - C_min) / s^2)``, which is ``|t| / sd`` for a
linear model: it starts at the Wald end, each step is one refit warm-started
along the linearised profile trace (the other parameters' regression on
``theta_i``), and it stops when ``rho`` is within ``tolerance`` of ``z``
(default 1 % of the half-width) or after ``max_refits`` refits
(:class:`~toolbox.identification.settings.ProfileSettings`). A refit whose replay
diverges (an open-loop unstable vehicle pushed far along a poorly determined
direction) counts as beyond the end: the next try is halfway back.

A refit whose cost is lower than the optimum's by more than ``restart_drop``
residual variances means the fit ended in a local minimum (it happens on
open-loop unstable vehicles and short trials): :class:`LocalMinimumError` carries
it, and the caller refits from there and starts the intervals again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import NDArray

from toolbox.identification.fit import Fit
from toolbox.identification.settings import ProfileSettings
from toolbox.identification.stats import Estimates

Array = NDArray[np.float64]
#: A refit with one parameter held: ``(name, value, start values, speed offsets) -> Fit``.
Refit = Callable[[str, float, Mapping[str, float], Array], Fit]


class LocalMinimumError(Exception):
    """A refit found a lower cost than the optimum the intervals were started from:
    the fit ended in a local minimum.

    Attributes
    ----------
    fit : Fit
        That refit (one parameter held; a start for the full fit).
    refits : int
        Refits made before it.
    """

    def __init__(self, fit: Fit, refits: int) -> None:
        super().__init__(f"a refit is {fit.cost:.6g}, below the optimum")
        self.fit, self.refits = fit, refits


def profile_intervals(
    fit: Fit,
    est: Estimates,
    refit: Refit,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    search: ProfileSettings | None = None,
    check: bool = True,
) -> tuple[Array, int]:
    """The ``est.level`` profile-likelihood interval of every parameter of ``est``.

    Parameters
    ----------
    fit : Fit
        The optimum (its cost, Jacobian and speed offsets).
    est : Estimates
        Its Wald estimates (values, sd, level, residual variance).
    refit : callable
        Re-minimises the cost with one parameter held (:data:`Refit`).
    bounds : mapping, optional
        Parameters' feasible ranges (an end reaching one stops there).
    search : ProfileSettings, optional
        Tolerance, refits per end, the drop that counts as a lower minimum.
    check : bool
        Raise :class:`LocalMinimumError` for a refit ``search.restart_drop``
        residual variances below the optimum (``False``: never).

    Returns
    -------
    ends : ndarray, shape (n, 2)
        Lower and upper end per parameter, in ``est.names`` order.
    refits : int
        Refits made.

    Raises
    ------
    LocalMinimumError
        A refit below the optimum (with ``check``).
    """
    search = search or ProfileSettings()
    trace = _trace(fit.jacobian, len(est.names))
    ends, count = np.empty((len(est.names), 2)), [0]
    floor = fit.cost - search.restart_drop * est.residual_variance if check else -math.inf

    def counted(name: str, value: float, start: Mapping[str, float], offsets: Array) -> Fit:
        got = refit(name, value, start, offsets)
        count[0] += 1
        if got.cost < floor:
            raise LocalMinimumError(got, count[0])
        return got

    for i, name in enumerate(est.names):
        lo, hi = (bounds or {}).get(name, (-math.inf, math.inf))
        for k, side in enumerate((-1.0, 1.0)):
            room = (est.values[i] - lo) if side < 0 else (hi - est.values[i])
            t = _end(fit, est, counted, trace[:, i], i, side, room, search)
            ends[i, k] = est.values[i] + side * t
    return ends, count[0]


def _trace(jacobian: Array, n: int) -> Array:
    """Per parameter column ``i < n``, the linearised move of every column of the
    Jacobian per unit move of parameter ``i`` on its profile: ``C[:, i] / C[i, i]``."""
    cov = np.linalg.pinv(jacobian.T @ jacobian)
    diag = np.diag(cov)[:n]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = cov[:, :n] / diag
    out[~np.isfinite(out)] = 0.0
    return out


def _end(
    fit: Fit,
    est: Estimates,
    refit: Refit,
    trace: Array,
    i: int,
    side: float,
    room: float,
    search: ProfileSettings,
) -> float:
    """Distance from the estimate to one end of the interval."""
    z, sd = est.z, float(est.sd[i])
    if not (math.isfinite(sd) and sd > 0.0):  # no information: the Wald end, as reported
        return z * sd
    room = 0.999 * room
    t_prev, r_prev, t = 0.0, 0.0, min(z * sd, room)
    for _ in range(search.max_refits):
        r = _signed_root(fit, est, refit, trace, i, side * t)
        if not math.isfinite(r):  # the refit diverged: the end lies nearer
            t = 0.5 * (t_prev + t)
            continue
        if abs(r - z) <= search.tolerance * z or (r < z and t >= room) or t == t_prev:
            return t
        slope = (r - r_prev) / (t - t_prev)
        step = (z - r) / slope if slope > 0.0 else t
        t_prev, r_prev = t, r
        t = min(float(np.clip(t + step, 0.25 * t, 4.0 * t)), room)
    # not converged: the last point evaluated (the Wald end if none could be)
    return t_prev if t_prev > 0.0 else z * sd


def _signed_root(
    fit: Fit, est: Estimates, refit: Refit, trace: Array, i: int, delta: float
) -> float:
    """``sqrt((P(theta_i + delta) - C_min) / s^2)`` (0 where the refit found a lower cost)."""
    start = dict(fit.values)
    for j, name in enumerate(est.names):
        start[name] = float(est.values[j] + trace[j] * delta)
    b = fit.offsets.size
    offsets = fit.offsets + (trace[trace.size - b :] * delta if b else 0.0)
    try:
        got = refit(est.names[i], float(est.values[i] + delta), start, offsets)
    except (ValueError, np.linalg.LinAlgError):  # a replay that diverged past the caps
        return math.inf
    rise = (got.cost - fit.cost) / est.residual_variance
    return math.sqrt(max(rise, 0.0)) if math.isfinite(rise) else math.inf
