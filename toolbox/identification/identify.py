"""``identify``: fit the family to trials, choose the structure on held-out trials, report.

1. **Prepare**: trials on their time bases (:mod:`.data`), the noise of each
   signal (given or estimated), the servo position limit (given).
2. **Choose the structure** (:func:`select_structure`): every candidate is
   fitted on all cross-validation folds but one and replayed on the one left
   out (only the initial states fitted there); the lowest held-out cost per
   residual wins (a candidate within
   ``parsimony`` of it with fewer parameters wins the tie).
3. **Fit** the chosen structure on every trial (output error, :mod:`.fit`),
   from equation-error start values (:mod:`.start`).
4. **Servo rate limit**: fitted on the rudder channel and kept only when it
   lowers that channel's cost beyond a chi-square test (p < 0.001) and binds
   below the fastest servo motion the commands ask for; otherwise the given value.
5. **Report**: estimates with intervals and correlations (:mod:`.stats`),
   identifiability warnings, residual whiteness, fit per trial and signal.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.stats import chi2

from toolbox.errors import ConfigError
from toolbox.identification.data import TrialData, noise_sigma, prepare, speed_sd
from toolbox.identification.family import NO_RATE_LIMIT, STRUCTURES, Structure
from toolbox.identification.fit import (
    SERVO_BOUNDS,
    Fit,
    held_out_cost,
    output_error_fit,
    replay_cost,
    staged_fit,
)
from toolbox.identification.profile import LocalMinimumError, Refit, profile_intervals
from toolbox.identification.replay import replay, trial_fits
from toolbox.identification.result import IdentificationResult, ServoReport
from toolbox.identification.settings import SIGNAL_INDEX, IdentificationSettings
from toolbox.identification.start import hull_start, servo_start
from toolbox.identification.stats import Estimates, estimates, ljung_box
from toolbox.trials.trial import Trial, check_trials

#: Smallest servo position limit assumed when none is given, rad.
DEFAULT_DELTA_MAX = math.radians(15.0)


@dataclass(frozen=True)
class Candidate:
    """One structure's cross-validation record."""

    structure: Structure
    cost: float  # held-out cost per residual
    fold_costs: tuple[float, ...]
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "structure": self.structure.name,
            "terms": list(self.structure.terms),
            "parameters": len(self.structure.hull_parameters) + 1,
            "held_out_cost": self.cost,
            "fold_costs": list(self.fold_costs),
            "seconds": self.seconds,
        }


def make_folds(data: Sequence[TrialData], k: int) -> list[list[int]]:
    """Trial indices of ``k`` folds: sorted by mean speed, then name, dealt round-robin."""
    order = sorted(range(len(data)), key=lambda i: (sum(data[i].speed), data[i].name))
    folds = [order[j::k] for j in range(k)]
    return [f for f in folds if f]


def _fit(
    data: Sequence[TrialData],
    st: Structure,
    sigma: np.ndarray,
    s: IdentificationSettings,
    fixed: dict[str, float],
    stride: int,
    start: dict[str, float] | None = None,
    final: bool = False,
    speed: list[float] | None = None,
) -> Fit:
    free = (*st.hull_parameters, "T_delta")
    if start is not None:
        return output_error_fit(
            data, free, start, sigma, s.fitted, max_nfev=s.max_nfev, stride=stride,
            fit_initial_state=final and s.fit_initial_state, speed_sd=speed if final else None,
        )  # fmt: skip
    return staged_fit(
        data, free, hull_start(data, st) | fixed, sigma, s.horizons, s.fitted,
        max_nfev=s.max_nfev, stride=stride, fit_initial_state=final and s.fit_initial_state,
        speed_sd=speed if final else None,
    )  # fmt: skip


def select_structure(
    data: Sequence[TrialData], sigma: np.ndarray, s: IdentificationSettings, fixed: dict[str, float]
) -> tuple[Structure, list[Candidate], str, dict[str, float] | None]:
    """The structure with the lowest held-out cost, every candidate's record, why, and
    its fit on every trial at the cross-validation stride (None without a selection).

    Each candidate is fitted once on every trial (staged); each fold's fit starts
    from that estimate and runs to convergence on its own trials, so only its start,
    never its optimum, has seen the held-out fold.
    """
    structures = [STRUCTURES[n] for n in s.structures]
    folds = make_folds(data, s.folds)
    if len(structures) == 1 or len(folds) < 2:
        why = "one candidate" if len(structures) == 1 else "fewer than two folds: no selection"
        return structures[0], [], why, None
    records, warm_fits = [], {}
    for st in structures:
        t0 = time.perf_counter()
        costs, total, count = [], 0.0, 0
        # One staged fit on every trial; each fold's fit starts from it (a few
        # Gauss-Newton steps instead of a staged fit per fold).
        warm = warm_fits[st.name] = _fit(data, st, sigma, s, fixed, s.stride).values
        for held in folds:
            train = [d for i, d in enumerate(data) if i not in held]
            test = [data[i] for i in held]
            fit = _fit(train, st, sigma, s, fixed, s.stride, warm)
            c, n = held_out_cost(test, fit.values, sigma, s.fitted)
            costs.append(c / n)
            total, count = total + c, count + n
        records.append(Candidate(st, total / count, tuple(costs), time.perf_counter() - t0))
    best = min(records, key=lambda c: c.cost)
    tied = [c for c in records if c.cost <= best.cost * (1.0 + s.parsimony)]
    chosen = min(tied, key=lambda c: (len(c.structure.hull_parameters), c.cost))
    why = (
        f"lowest held-out cost per residual ({best.cost:.4g}) over {len(folds)} folds"
        if chosen is best
        else f"fewest parameters among the candidates within {100 * s.parsimony:g} % of the "
        f"lowest held-out cost ({best.structure.name}: {best.cost:.4g}; "
        f"{chosen.structure.name}: {chosen.cost:.4g})"
    )
    return chosen.structure, records, why, warm_fits[chosen.structure.name]


def _delta_max(trials: Sequence[Trial], s: IdentificationSettings) -> float:
    if s.delta_max_deg > 0:
        return math.radians(s.delta_max_deg)
    peak = max(float(np.max(np.abs(t.signal("delta_cmd")))) for t in trials)
    return max(DEFAULT_DELTA_MAX, peak)


def _servo(
    data: Sequence[TrialData], fit: Fit, sigma: np.ndarray, s: IdentificationSettings
) -> tuple[Fit | None, ServoReport]:
    """The rate-limit test (module docstring, step 4)."""
    given = math.radians(s.rate_max_deg_s)
    states = replay(data, fit.values)
    peak = max(
        float(np.max(np.abs(np.diff(m[:, 3]) / d.inputs[:, 2])))
        for d, m in zip(data, states, strict=True)
    )
    measured = any(d.measured[3] for d in data)
    if s.rate_limit == "off" or not measured:
        why = "not tested (rate_limit = off)" if measured else "no trial measures the rudder angle"
        return None, ServoReport(given, False, peak, why, math.nan)
    only_delta = (False, False, False, True)
    base_cost, _ = replay_cost(data, fit.values, sigma, only_delta)
    start = dict(fit.values) | {"rate_max": 0.9 * peak}
    limited = output_error_fit(
        data, ("T_delta", "rate_max"), start, sigma, only_delta, max_nfev=s.max_nfev
    )
    rate = limited.values["rate_max"]
    s2 = limited.cost / max(limited.samples - 2, 1)
    gain = (base_cost - limited.cost) / s2
    threshold = float(chi2.ppf(0.999, 1))
    if gain > threshold and rate < 0.98 * peak:
        why = (
            f"identified: it lowers the rudder channel's cost by {gain:.3g} (chi-square "
            f"threshold {threshold:.3g}) and binds below the {math.degrees(peak):.3g} deg/s "
            "the commands ask of the servo"
        )
        return limited, ServoReport(rate, True, peak, why, gain)
    why = (
        f"not identifiable: the commands never drive the servo faster than "
        f"{math.degrees(peak):.3g} deg/s and a limit below that does not fit the rudder "
        f"angle better (cost change {gain:.3g}, threshold {threshold:.3g}); the given value is used"
    )
    return None, ServoReport(given, False, peak, why, gain)


def _profile(
    data: Sequence[TrialData],
    fit: Fit,
    sigma: np.ndarray,
    s: IdentificationSettings,
    speed: list[float] | None,
) -> tuple[Fit, Estimates, int, int]:
    """The final fit with the profile-likelihood intervals (:mod:`.profile`), the refits
    and the restarts made: each refit is the final fit's problem with one parameter
    held; a refit below the optimum restarts the fit from it (at most ``[profile]
    restarts`` times, then the intervals are taken as they come)."""
    refits = 0
    for restart in range(s.profile.restarts + 1):
        est = _estimates(fit, s)
        refit = _refitter(data, fit, sigma, s, speed)
        check = restart < s.profile.restarts
        try:
            ends, n = profile_intervals(fit, est, refit, SERVO_BOUNDS, s.profile, check)
        except LocalMinimumError as found:  # from exactly that point: its cost is the start
            refits += found.refits
            low = found.fit
            fit = _final_fit(data, fit.names, low.values, low.x0, low.offsets, sigma, s, speed)
            continue
        return fit, replace(est, ends=ends), refits + n, restart
    raise AssertionError("unreachable: the last round never restarts")


def _refitter(
    data: Sequence[TrialData],
    fit: Fit,
    sigma: np.ndarray,
    s: IdentificationSettings,
    speed: list[float] | None,
) -> Refit:
    """``fit``'s problem refitted with one parameter held (:data:`~.profile.Refit`)."""

    def refit(name: str, value: float, start: Mapping[str, float], b: np.ndarray) -> Fit:
        free = tuple(n for n in fit.names if n != name)
        return _final_fit(data, free, dict(start) | {name: value}, fit.x0, b, sigma, s, speed)

    return refit


def _final_fit(
    data: Sequence[TrialData],
    free: Sequence[str],
    start: Mapping[str, float],
    x0: np.ndarray,
    offsets: np.ndarray,
    sigma: np.ndarray,
    s: IdentificationSettings,
    speed: list[float] | None,
) -> Fit:
    """The final fit's problem (every sample, initial states and speed offsets as
    configured) for the ``free`` parameters, from ``start``, ``x0`` and ``offsets``."""
    return output_error_fit(
        data, free, start, sigma, s.fitted, x0_start=x0, max_nfev=s.max_nfev,
        stride=s.final_stride, fit_initial_state=s.fit_initial_state, speed_sd=speed,
        offset_start=offsets if speed is not None else None,
    )  # fmt: skip


def _estimates(fit: Fit, s: IdentificationSettings) -> Estimates:
    """Wald estimates of ``fit``'s free parameters (:func:`~.stats.estimates`)."""
    values = np.array([fit.values[n] for n in fit.names])
    return estimates(fit.names, values, fit.jacobian, fit.cost, s.level)


#: The settings' ``[noise]`` key of each state signal (v, r, psi, delta).
NOISE_KEYS = ("v_m_s", "r_deg_s", "psi_deg", "delta_deg")


def _check_noise(sigma: np.ndarray, data: Sequence[TrialData], s: IdentificationSettings) -> None:
    """A fitted signal whose noise is 0, or at most ``[noise] floor`` of its scale
    (estimated from a noise-free or quantised log, none given), cannot weight the
    fit: a one-line :class:`ConfigError` naming it and the ``[noise]`` key that gives it."""
    scale = np.zeros(sigma.size)
    for d in data:
        scale = np.maximum(scale, np.where(d.measured, np.max(np.abs(d.outputs), axis=0), 0.0))
    zero = [
        name
        for name, i in SIGNAL_INDEX.items()
        if s.fitted[i] and sigma[i] <= s.noise.floor * scale[i]  # NaN: never measured
    ]
    if zero:
        keys = ", ".join(NOISE_KEYS[SIGNAL_INDEX[n]] for n in zero)
        found = ", ".join(f"{n} {sigma[SIGNAL_INDEX[n]]:.3g}" for n in zero)
        raise ConfigError(
            f"identify: the trials' {', '.join(zero)} show no measurement noise (estimated "
            f"sigma {found}, at most {s.noise.floor:g} of the signal: a noise-free or quantised "
            f"log); give it in the settings' [noise] table ({keys}) or leave the signal out "
            "of signals"
        )


def identify(
    trials: Sequence[Trial], settings: IdentificationSettings | None = None
) -> IdentificationResult:
    """Identify the vehicle of ``trials`` (see the module docstring).

    The linear algebra of the fits runs on one BLAS thread (``threadpoolctl``):
    its matrices are tall and narrow (a few thousand rows per trial, about 20
    columns), where OpenBLAS's threads only add overhead, and on a loaded
    machine they made each SVD some ten times slower.

    Raises
    ------
    ConfigError
        No trial, or a trial that cannot be replayed (uneven sampling).
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _identify(trials, settings)


def _identify(
    trials: Sequence[Trial], settings: IdentificationSettings | None
) -> IdentificationResult:
    if settings is not None and not isinstance(settings, IdentificationSettings):
        raise ConfigError(
            f"identify: settings = {settings!r:.40} must be IdentificationSettings (or None)"
        )
    s = settings or IdentificationSettings()
    if isinstance(trials, (list, tuple)) and not trials:
        raise ConfigError("identify needs at least one trial")
    trials = check_trials(trials, "identify")
    t_start = time.perf_counter()
    delta_max = _delta_max(trials, s)
    data = [prepare(t, delta_max, s.hold, s.speed_window) for t in trials]
    estimated = noise_sigma(data)
    given = np.array(s.noise.given())
    sigma = np.where(given > 0, given, estimated)
    _check_noise(sigma, data, s)
    fitted = tuple(f and np.isfinite(sigma[i]) for i, f in enumerate(s.fitted))
    s = replace(
        s, signals=tuple(n for n, i in (("v", 0), ("r", 1), ("psi", 2), ("delta", 3)) if fitted[i])
    )
    sigma = np.nan_to_num(sigma, nan=1.0)
    fixed = {"T_delta": servo_start(data), "rate_max": NO_RATE_LIMIT}
    t_sel = time.perf_counter()
    structure, candidates, why, warm = select_structure(data, sigma, s, fixed)
    t_fit = time.perf_counter()
    speed = speed_sd(trials) if s.speed_offset and math.isinf(s.speed_window) else None
    if warm is None:  # no selection: the staged fit at the cross-validation stride first
        one = s.stride == s.final_stride
        coarse = _fit(data, structure, sigma, s, fixed, s.stride, final=one, speed=speed)
        warm = None if one else coarse.values
        fit = coarse
    if warm is not None:
        fit = _fit(data, structure, sigma, s, fixed, s.final_stride, warm, True, speed)
    limited, servo = _servo(data, fit, sigma, s)
    if limited is not None:
        fixed_rate = dict(fit.values) | {
            "rate_max": limited.values["rate_max"],
            "T_delta": limited.values["T_delta"],
        }
        fit = _fit(data, structure, sigma, s, fixed_rate, s.final_stride, fixed_rate, True, speed)
        fit = replace(fit, values=fit.values | {"rate_max": servo.rate_max})
    est, refits, restarts = _estimates(fit, s), 0, 0
    if s.intervals == "profile":
        fit, est, refits, restarts = _profile(data, fit, sigma, s, speed)
    residuals = {
        d.name: {
            name: ljung_box(res[:, i], s.lags)
            for name, i in (("v", 0), ("r", 1), ("psi", 2), ("delta", 3))
            if d.measured[i] and fitted[i]
        }
        for d, res in zip(data, fit.residuals, strict=True)
    }
    speeds = [d.speed for d in data]
    model_rate = servo.rate_max if math.isfinite(servo.rate_max) else NO_RATE_LIMIT
    return IdentificationResult(
        trials=tuple(t.summary() for t in trials),
        settings=s,
        sigma=tuple(float(x) for x in sigma),
        sigma_estimated=tuple(float(x) for x in estimated),
        structure=structure,
        candidates=tuple(candidates),
        why=why,
        values=dict(fit.values) | {"rate_max": model_rate},
        estimates=est,
        servo=servo,
        delta_max=delta_max,
        speed_range=(min(a for a, _ in speeds), max(b for _, b in speeds)),
        fits=trial_fits(data, dict(fit.values) | {"rate_max": model_rate}),
        residuals=residuals,
        cost=fit.cost,
        samples=fit.samples,
        timings={
            "selection_s": t_fit - t_sel,
            "fit_s": time.perf_counter() - t_fit,
            "interval_refits": refits,
            "interval_restarts": restarts,
            "total_s": time.perf_counter() - t_start,
        },
    )
