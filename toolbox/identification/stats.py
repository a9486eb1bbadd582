"""What the estimates are worth: covariance, intervals, correlations, identifiability, residuals.

* **Covariance.** ``C = s^2 (J^T J)^+`` at the optimum (``J`` the Jacobian of the
  normalised residuals, ``s^2 = cost / (samples - parameters)``), from the SVD
  of ``J``; 95 % Wald intervals ``theta +- 1.96 sqrt(C_ii)`` (normal
  approximation), or the profile-likelihood intervals of :mod:`.profile` when
  given (``ends``).
* **Identifiability warnings.** A parameter the data do not determine (no
  finite sd: the Jacobian has no information along it), a pair whose
  correlation exceeds ``0.95`` in magnitude, and a direction of the parameter
  space along which the data carry almost no information (the condition
  number of the column-scaled ``J`` above ``1e6``). Beside them, not a warning
  about the data: a term whose interval includes 0 (the data cannot tell it
  from 0, so the structure may not need it).
* **Residual checks.** Per trial and signal, the autocorrelation of the
  residuals at lags 1..``lags`` and the Ljung-Box statistic
  ``Q = N (N + 2) sum rho_k^2 / (N - k)`` with its chi-square p-value: white
  residuals (the noise) give large p; small p means a model error the
  intervals do not account for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2, norm

Array = NDArray[np.float64]
#: Correlation above which a pair is flagged.
CORRELATION_LIMIT = 0.95
#: Condition number of the scaled Jacobian above which the fit is flagged.
CONDITION_LIMIT = 1e6


@dataclass(frozen=True)
class Estimates:
    """Estimates of the free parameters with their covariance.

    Attributes
    ----------
    names : tuple of str
    values, sd : ndarray, shape (n,)
        Estimates and standard deviations.
    covariance, correlation : ndarray, shape (n, n)
    level : float
        Coverage of :meth:`interval` (e.g. 0.95).
    condition : float
        Condition number of the column-scaled Jacobian.
    ends : ndarray, shape (n, 2), optional
        Profile-likelihood interval ends (:mod:`.profile`); ``None``: Wald intervals.
    residual_variance : float
        ``s^2``.
    """

    names: tuple[str, ...]
    values: Array
    sd: Array
    covariance: Array
    correlation: Array
    level: float
    condition: float
    residual_variance: float
    ends: Array | None = None

    @property
    def method(self) -> str:
        """``profile`` or ``wald``: what :meth:`interval` returns."""
        return "wald" if self.ends is None else "profile"

    @property
    def z(self) -> float:
        """Normal quantile of the two-sided interval."""
        return float(norm.ppf(0.5 + 0.5 * self.level))

    def interval(self, name: str) -> tuple[float, float]:
        """The ``level`` interval of one parameter (profile-likelihood when given)."""
        if self.ends is None:
            return self.wald_interval(name)
        i = self.names.index(name)
        return float(self.ends[i, 0]), float(self.ends[i, 1])

    def wald_interval(self, name: str) -> tuple[float, float]:
        """``theta +- z sd`` of one parameter."""
        i = self.names.index(name)
        h = self.z * self.sd[i]
        return float(self.values[i] - h), float(self.values[i] + h)

    def undetermined(self) -> tuple[str, ...]:
        """Parameters the data carry no information on (no finite, positive sd)."""
        return tuple(
            n for n, s in zip(self.names, self.sd, strict=True) if not (math.isfinite(s) and s > 0)
        )

    def includes_zero(self) -> tuple[str, ...]:
        """Parameters whose interval includes 0 (the data cannot tell the term from 0)."""
        return tuple(n for n in self.names if self.interval(n)[0] <= 0.0 <= self.interval(n)[1])

    def warnings(self) -> list[str]:
        """Plain-sentence identifiability warnings (empty when none)."""
        out = [
            f"{n} is not determined by the data: they carry no information on it"
            for n in self.undetermined()
        ]
        n_names = len(self.names)
        for i in range(n_names):
            for j in range(i + 1, n_names):
                c = self.correlation[i, j]
                if abs(c) > CORRELATION_LIMIT:
                    out.append(
                        f"{self.names[i]} and {self.names[j]} are correlated ({c:+.3f}): the "
                        "data determine a combination of them better than either"
                    )
        if self.condition > CONDITION_LIMIT:
            out.append(
                f"the scaled Jacobian's condition number is {self.condition:.3g}: some "
                "combination of parameters is (nearly) unidentifiable from these trials"
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        """Estimates, intervals, sd, correlation matrix, warnings."""
        return {
            "level": self.level,
            "interval_method": self.method,
            "parameters": {
                n: {
                    "value": float(v),
                    "sd": float(s),
                    "interval": list(self.interval(n)),
                    "wald_interval": list(self.wald_interval(n)),
                }
                for n, v, s in zip(self.names, self.values, self.sd, strict=True)
            },
            "correlation": {
                "names": list(self.names),
                "matrix": [[float(x) for x in row] for row in self.correlation],
            },
            "condition_number": self.condition,
            "residual_variance": self.residual_variance,
            "warnings": self.warnings(),
            "includes_zero": list(self.includes_zero()),
        }


def estimates(
    names: tuple[str, ...], values: Array, jacobian: Array, cost: float, level: float = 0.95
) -> Estimates:
    """:class:`Estimates` of the first ``len(names)`` columns of ``jacobian``.

    The other columns (nuisance parameters, if any) are marginalised: the
    covariance block comes from the inverse of the whole information matrix.
    """
    m, n_all = jacobian.shape
    scale = np.linalg.norm(jacobian, axis=0)
    scale[scale == 0.0] = 1.0
    _, s, Vt = np.linalg.svd(jacobian / scale, full_matrices=False)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    s2 = cost / max(m - n_all, 1)
    keep = s > s[0] * 1e-12
    inv = (Vt[keep].T / s[keep] ** 2) @ Vt[keep]
    cov_all = s2 * inv / np.outer(scale, scale)
    n = len(names)
    cov = cov_all[:n, :n]
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(sd, sd)
    corr[~np.isfinite(corr)] = 0.0
    np.fill_diagonal(corr, 1.0)
    return Estimates(names, np.asarray(values, float), sd, cov, corr, level, condition, s2)


def ljung_box(residual: Array, lags: int) -> dict[str, Any]:
    """Autocorrelation at lags 1..``lags`` and the Ljung-Box test of one residual series."""
    x = residual[np.isfinite(residual)]
    x = x - x.mean()
    n = x.size
    lags = min(lags, n - 2)
    denom = float(x @ x)
    if n < 3 or denom == 0.0 or lags < 1:
        return {"samples": int(n), "rho": [], "q": 0.0, "p_value": 1.0, "outside_band": 0.0}
    rho = np.array([float(x[:-k] @ x[k:]) / denom for k in range(1, lags + 1)])
    q = float(n * (n + 2) * np.sum(rho**2 / (n - np.arange(1, lags + 1))))
    band = 1.96 / math.sqrt(n)
    return {
        "samples": int(n),
        "rho": [float(r) for r in rho],
        "q": q,
        "p_value": float(chi2.sf(q, lags)),
        "outside_band": float(np.mean(np.abs(rho) > band)),
    }
