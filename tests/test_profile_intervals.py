"""Profile-likelihood intervals: Wald's for a linear model, the cost's own shape otherwise."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import pytest
from scipy.optimize import least_squares

from toolbox.identification.fit import Fit
from toolbox.identification.profile import profile_intervals
from toolbox.identification.settings import ProfileSettings
from toolbox.identification.stats import Estimates, estimates

Model = Callable[[np.ndarray, np.ndarray], np.ndarray]
NAMES = ("a", "b")
TOLERANCE = ProfileSettings().tolerance
X = np.linspace(0.0, 2.0, 12)


def linear(p: np.ndarray, x: np.ndarray) -> np.ndarray:
    return p[0] + p[1] * x


def exponential(p: np.ndarray, x: np.ndarray) -> np.ndarray:
    return p[0] * np.exp(p[1] * x)


def _fit(model: Model, y: np.ndarray, p0: np.ndarray, held: tuple[int, float] | None) -> Fit:
    """Least squares of ``model`` to ``y`` (unit noise), one parameter held if asked."""
    free = [i for i in range(2) if held is None or i != held[0]]

    def full(z: np.ndarray) -> np.ndarray:
        p = p0.copy()
        p[free] = z
        if held is not None:
            p[held[0]] = held[1]
        return p

    sol = least_squares(lambda z: model(full(z), X) - y, p0[free], xtol=1e-14, ftol=1e-14)
    p = full(sol.x)
    return Fit(
        NAMES, dict(zip(NAMES, p.tolist(), strict=True)), np.zeros((0, 4)),
        float(np.sum(sol.fun**2)), X.size, sol.jac, [], int(sol.nfev), str(sol.message),
    )  # fmt: skip


def _problem(model: Model, truth: np.ndarray, noise: float) -> tuple[Fit, Estimates, Callable]:
    y = model(truth, X) + noise * np.random.default_rng(7).standard_normal(X.size)
    best = _fit(model, y, truth.copy(), None)
    p_hat = np.array([best.values[n] for n in NAMES])
    est = estimates(NAMES, p_hat, best.jacobian, best.cost)

    def refit(name: str, value: float, start: Mapping[str, float], offsets: np.ndarray) -> Fit:
        p0 = np.array([start[n] for n in NAMES])
        return _fit(model, y, p0, (NAMES.index(name), value))

    return best, est, refit


def test_linear_model_gives_the_wald_interval() -> None:
    best, est, refit = _problem(linear, np.array([1.0, -0.5]), 0.3)
    ends, refits = profile_intervals(best, est, refit)
    for i, name in enumerate(NAMES):
        np.testing.assert_allclose(ends[i], est.wald_interval(name), rtol=1e-6, atol=1e-9)
    assert refits == 4  # one refit per end: the Wald end is already on the profile


def test_nonlinear_model_ends_lie_on_the_chi_square_contour() -> None:
    best, est, refit = _problem(exponential, np.array([1.0, 0.9]), 0.6)
    ends, _ = profile_intervals(best, est, refit)
    for i, name in enumerate(NAMES):
        for end in ends[i]:
            held = refit(name, end, best.values, np.zeros(0))
            rise = (held.cost - best.cost) / est.residual_variance
            assert np.sqrt(rise) == pytest.approx(est.z, rel=3 * TOLERANCE), (name, end)
        wald = est.wald_interval(name)
        assert not np.allclose(ends[i], wald, rtol=1e-3)  # the cost is not quadratic here
        assert ends[i][0] < est.values[i] < ends[i][1]


def test_estimates_report_the_profile_interval_beside_wald() -> None:
    best, est, refit = _problem(exponential, np.array([1.0, 0.9]), 0.6)
    ends, _ = profile_intervals(best, est, refit)
    with_profile = Estimates(**{**est.__dict__, "ends": ends})
    d = with_profile.to_dict()
    assert d["interval_method"] == "profile" and est.to_dict()["interval_method"] == "wald"
    assert d["parameters"]["b"]["interval"] == list(ends[1])
    assert d["parameters"]["b"]["wald_interval"] == list(est.wald_interval("b"))


def test_bound_stops_the_search() -> None:
    best, est, refit = _problem(linear, np.array([1.0, -0.5]), 0.3)
    lo_b = est.values[1] - 0.5 * est.z * est.sd[1]
    ends, _ = profile_intervals(best, est, refit, {"b": (lo_b, np.inf)})
    assert lo_b * 1.0 <= ends[1][0] <= est.values[1] - 0.499 * est.z * est.sd[1]


def test_an_unknown_interval_method_is_one_line() -> None:
    from toolbox.errors import ConfigError
    from toolbox.identification.settings import IdentificationSettings

    with pytest.raises(ConfigError, match=r"intervals = 'bootstrap'.*profile, wald"):
        IdentificationSettings(intervals="bootstrap")
    with pytest.raises(ConfigError, match=r"profile.tolerance = 0.0.*0 < x <= 0.5"):
        ProfileSettings(tolerance=0.0)
    with pytest.raises(ConfigError, match=r"profile.restarts = -1"):
        ProfileSettings(restarts=-1)


def test_a_refit_that_diverges_counts_as_beyond_the_end() -> None:
    """Refits past 0.8 of the Wald half-width raise (a replay that blew up): the search
    backs off and reports a point it could evaluate, never a crash or an inf."""
    best, est, refit = _problem(linear, np.array([1.0, -0.5]), 0.3)

    def fragile(name: str, value: float, start: Mapping[str, float], offsets: np.ndarray) -> Fit:
        i = NAMES.index(name)
        if abs(value - est.values[i]) > 0.8 * est.z * est.sd[i]:
            raise ValueError("array must not contain infs or NaNs")
        return refit(name, value, start, offsets)

    ends, _ = profile_intervals(best, est, fragile)
    for i in range(2):
        half = np.abs(ends[i] - est.values[i])
        assert np.all(np.isfinite(ends[i])) and np.all(half <= 0.8 * est.z * est.sd[i])
        assert np.all(half > 0.5 * est.z * est.sd[i])


def test_a_refit_below_the_optimum_is_reported_as_a_local_minimum() -> None:
    """Started from a point that is not the optimum (its cost 10 residual variances too
    high), the first refit already does better: the fit ended in a local minimum."""
    from dataclasses import replace

    from toolbox.identification.profile import LocalMinimumError

    best, est, refit = _problem(exponential, np.array([1.0, 0.9]), 0.6)
    stuck = replace(best, cost=best.cost + 10.0 * est.residual_variance)
    with pytest.raises(LocalMinimumError) as found:
        profile_intervals(stuck, est, refit)
    assert found.value.refits == 1 and found.value.fit.cost < stuck.cost
    ends, _ = profile_intervals(stuck, est, refit, check=False)  # the intervals as they come
    assert np.all(np.isfinite(ends))
