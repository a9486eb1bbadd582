"""Output-error (simulation-error) least squares over all trials at once.

The cost is ``sum over trials, signals s and samples k of ((y_model - y)/sigma_s)^2``:
the model is replayed from each trial's initial state with the recorded rudder
command and surge speed (:mod:`~toolbox.identification.simulator`), never fed
the measured states. The free parameters are the structure's mass-normalised
hull terms, the servo time constant (and rate limit, when asked) and, as
nuisance parameters, each trial's initial state (the first sample is as noisy
as any other). ``scipy.optimize.least_squares`` (trust-region reflective, the
analytic Jacobian from the forward sensitivities, ``x_scale="jac"``) minimises it.

With ``sigma`` the measurement noise, the cost is the negative log-likelihood of
white Gaussian noise (up to constants), and ``s^2 (J^T J)^-1`` (``s^2`` the
residual variance per degree of freedom) the asymptotic covariance of the
estimates; :mod:`~toolbox.identification.stats` turns it into intervals.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from toolbox.identification.data import TrialData
from toolbox.identification.family import NO_RATE_LIMIT, PARAMETERS, SERVO
from toolbox.identification.simulator import NX, Batch, simulate

Array = NDArray[np.float64]
#: Residual that stands for a replay that diverged (in units of sigma).
DIVERGED = 1e6
#: Largest magnitude of a Jacobian entry (a replay on the edge of diverging can give
#: finite entries whose products overflow in the optimiser).
JACOBIAN_CAP = 1e30
#: Replays and residual stride of each window stage of :func:`staged_fit` (it only
#: has to bring the estimate into the basin of the whole-trial fit).
STAGE_NFEV, STAGE_STRIDE = 20, 5
#: Step of the central differences of the speed offsets, m/s.
SPEED_STEP = 1e-5
#: Bounds of the servo parameters: time constant (s), rate limit (rad/s).
SERVO_BOUNDS = {"T_delta": (1e-3, 5.0), "rate_max": (1e-3, NO_RATE_LIMIT)}


@dataclass(frozen=True)
class Fit:
    """One output-error fit.

    Attributes
    ----------
    names : tuple of str
        Free model parameters (hull terms, servo), in :data:`PARAMETERS` order.
    values : dict of str to float
        Every parameter of the superset (absent terms 0, fixed servo values).
    x0 : ndarray, shape (T, NX)
        Fitted initial states.
    cost : float
        Final cost (sum of squared normalised residuals).
    samples : int
        Residuals (samples x signals).
    jacobian : ndarray, shape (samples, n_free)
        Weighted Jacobian at the optimum (model parameters then initial states).
    residuals : list of ndarray
        Per trial, (N, NX) normalised residuals (NaN where not fitted).
    nfev : int
        Replays made.
    status : str
        The optimiser's message.
    offsets : ndarray, shape (T,) or (0,)
        Fitted speed offsets of the trials, m/s (none without ``speed_sd``).
    """

    names: tuple[str, ...]
    values: dict[str, float]
    x0: Array
    cost: float
    samples: int
    jacobian: Array
    residuals: list[Array]
    nfev: int
    status: str
    offsets: Array = field(default_factory=lambda: np.zeros(0))

    @property
    def vector(self) -> Array:
        """Every parameter in :data:`PARAMETERS` order."""
        return np.array([self.values[n] for n in PARAMETERS])


def parameter_vector(values: Mapping[str, float]) -> Array:
    """:data:`PARAMETERS` vector of ``values`` (absent hull terms 0, no rate limit)."""
    base = {n: 0.0 for n in PARAMETERS} | {"rate_max": NO_RATE_LIMIT}
    return np.array([float((base | dict(values))[n]) for n in PARAMETERS])


@dataclass(frozen=True)
class _Problem:
    batch: Batch
    data: tuple[TrialData, ...]
    free: tuple[int, ...]  # indices into PARAMETERS
    x0_free: tuple[tuple[int, ...], ...]  # per trial, state indices fitted
    sigma: Array  # (NX,)
    fitted: tuple[bool, ...]  # per state: in the cost
    base: Array
    stride: int = 1  # residuals at every stride-th sample
    speed_weight: Array | None = None  # (T,) 1 / prior sd of each trial's speed offset
    x0_base: Array = field(init=False)  # (T, NX) first samples
    mask: tuple[NDArray[np.bool_], ...] = field(init=False)  # per trial, (NX,) states in the cost

    def __post_init__(self) -> None:
        # Computed once: a staged fit's problem has hundreds of windows.
        object.__setattr__(self, "x0_base", np.array([d.x0 for d in self.data]))
        masks = tuple(
            np.array([d.measured[i] and self.fitted[i] for i in range(NX)]) for d in self.data
        )
        object.__setattr__(self, "mask", masks)

    def split(self, z: Array) -> tuple[Array, Array]:
        p = self.base.copy()
        p[list(self.free)] = z[: len(self.free)]
        x0 = self.x0_base.copy()
        k = len(self.free)
        for t, idx in enumerate(self.x0_free):
            x0[t, list(idx)] = z[k : k + len(idx)]
            k += len(idx)
        return p, x0

    def offsets(self, z: Array) -> Array:
        """Each trial's speed offset (m/s; the last entries of ``z``), or none."""
        n = 0 if self.speed_weight is None else len(self.data)
        return z[z.size - n :]

    def shifted(self, b: Array) -> Batch:
        """The batch with each trial's speed moved by ``b`` (m/s)."""
        if b.size == 0:
            return self.batch
        inputs = self.batch.inputs.copy()
        inputs[:, :, 1] += b[:, None]
        return Batch(inputs, self.batch.steps)

    def residuals(self, z: Array) -> list[Array]:
        p, x0 = self.split(z)
        X, _, _ = simulate(self.shifted(self.offsets(z)), p, x0)
        return [self._trial_residual(t, x0[t], X[t]) for t in range(len(self.data))]

    def _trial_residual(self, t: int, x0: Array, X: Array) -> Array:
        d = self.data[t]
        n = d.outputs.shape[0]
        model = np.vstack([x0, X[: n - 1]])
        with np.errstate(over="ignore", invalid="ignore"):  # a diverged replay: flat() caps it
            r = (model - d.outputs) / self.sigma
        r[:, ~self.mask[t]] = np.nan
        return r

    def flat(self, z: Array) -> Array:
        parts = [r[:: self.stride, m] for r, m in zip(self.residuals(z), self.mask, strict=True)]
        if self.speed_weight is not None:
            parts.append(self.speed_weight * self.offsets(z))
        out = np.concatenate([p.ravel() for p in parts])
        out[~np.isfinite(out)] = DIVERGED
        return np.clip(out, -DIVERGED, DIVERGED)

    def jacobian(self, z: Array) -> Array:
        p, x0 = self.split(z)
        b = self.offsets(z)
        X, Jp, Jx = simulate(self.shifted(b), p, x0, sensitivities=True)
        dU = self._speed_sensitivity(p, x0, b)
        assert Jp is not None and Jx is not None
        n_z = z.size
        blocks = []
        k0 = len(self.free)
        offsets = np.cumsum([0, *(len(i) for i in self.x0_free)])
        for t, (d, m) in enumerate(zip(self.data, self.mask, strict=True)):
            n = d.outputs.shape[0]
            J = np.zeros((n, NX, n_z))
            J[1:, :, : len(self.free)] = Jp[t, : n - 1][:, :, list(self.free)]
            idx = list(self.x0_free[t])
            cols = slice(k0 + offsets[t], k0 + offsets[t + 1])
            J[1:, :, cols] = Jx[t, : n - 1][:, :, idx]
            J[0, idx, cols] = np.eye(len(idx))
            if dU is not None:
                J[1:, :, n_z - len(self.data) + t] = dU[t, : n - 1]
            with np.errstate(over="ignore", invalid="ignore"):  # a diverged replay: 0 below
                J /= self.sigma[None, :, None]
            # where flat() capped the residual (a diverged replay), it does not move
            r = self._trial_residual(t, x0[t], X[t])
            with np.errstate(invalid="ignore"):
                J[~(np.abs(r) < DIVERGED) & self.mask[t][None, :]] = 0.0
            blocks.append(J[:: self.stride, m, :].reshape(-1, n_z))
        if self.speed_weight is not None:
            prior = np.zeros((len(self.data), n_z))
            prior[:, n_z - len(self.data) :] = np.diag(self.speed_weight)
            blocks.append(prior)
        out = np.concatenate(blocks)
        out[~np.isfinite(out)] = 0.0
        return np.clip(out, -JACOBIAN_CAP, JACOBIAN_CAP)

    def _speed_sensitivity(self, p: Array, x0: Array, b: Array) -> Array | None:
        """``dX/db`` (T, S, NX) of each trial's speed offset: central differences
        (two replays for all trials at once; a trial's offset moves only its rows)."""
        if self.speed_weight is None:
            return None
        h = SPEED_STEP
        Xp, _, _ = simulate(self.shifted(b + h), p, x0)
        Xm, _, _ = simulate(self.shifted(b - h), p, x0)
        with np.errstate(over="ignore", invalid="ignore"):  # diverged: 0 in jacobian()
            return (Xp - Xm) / (2.0 * h)


def output_error_fit(
    data: Sequence[TrialData],
    free: Sequence[str],
    start: Mapping[str, float],
    sigma: Array,
    fitted: Sequence[bool] = (True, True, True, True),
    x0_start: Array | None = None,
    max_nfev: int = 60,
    stride: int = 1,
    fit_initial_state: bool = False,
    speed_sd: Sequence[float] | None = None,
    offset_start: Array | None = None,
) -> Fit:
    """Fit the ``free`` parameters (names of :data:`PARAMETERS`) to ``data``.

    Parameters
    ----------
    start : mapping
        Start values of the free parameters and values of the fixed ones
        (missing hull terms 0, the rate limit off unless given).
    sigma : ndarray, shape (NX,)
        Noise (weight) of each state signal ``v, r, psi, delta``.
    fitted : sequence of 4 bool
        Which measured signals enter the cost.
    x0_start : ndarray, shape (T, NX), optional
        Start values of the initial states (default: the first samples).
    max_nfev : int
        Most replays the optimiser may make.
    stride : int
        Residuals at every ``stride``-th sample only (a cheaper, slightly less
        efficient cost; the replay still runs at every sample).
    fit_initial_state : bool
        Fit each trial's initial state too (nuisance parameters), instead of
        starting from the first sample.
    speed_sd : sequence of float, optional
        Per trial, the standard deviation (m/s) of the error of its speed input
        (e.g. ``sigma_u / sqrt(N)`` for a constant speed taken as the mean of
        ``N`` noisy samples). Each trial's speed offset ``b`` is then a nuisance
        parameter with the residual ``b / speed_sd`` (errors in variables: the
        input's own error enters the covariance). Default: the speed is exact.
    offset_start : ndarray, shape (T,), optional
        Start values of the speed offsets (default 0; with ``speed_sd`` only).
    """
    data = tuple(data)
    batch = Batch.of([d.inputs for d in data])
    free_idx = tuple(PARAMETERS.index(n) for n in PARAMETERS if n in set(free))
    x0_free = tuple(
        tuple(i for i in range(NX) if d.measured[i] and fitted[i] and fit_initial_state)
        for d in data
    )
    weight = None if speed_sd is None else 1.0 / np.asarray(speed_sd, float)
    problem = _Problem(
        batch, data, free_idx, x0_free, np.asarray(sigma, float), tuple(fitted),
        parameter_vector(start), stride, weight,
    )  # fmt: skip
    x0 = np.array([d.x0 for d in data]) if x0_start is None else np.asarray(x0_start)
    z0 = np.concatenate(
        [
            problem.base[list(free_idx)],
            *(x0[t, list(i)] for t, i in enumerate(x0_free)),
            np.zeros(0)
            if weight is None
            else np.zeros(len(data))
            if offset_start is None
            else np.asarray(offset_start, float),
        ]
    )
    lo, hi = np.full(z0.size, -np.inf), np.full(z0.size, np.inf)
    for k, i in enumerate(free_idx):
        if PARAMETERS[i] in SERVO:
            lo[k], hi[k] = SERVO_BOUNDS[PARAMETERS[i]]
            z0[k] = np.clip(z0[k], lo[k] * 1.0001, hi[k] / 1.0001)
    sol = least_squares(
        problem.flat, z0, jac=problem.jacobian, bounds=(lo, hi), method="trf",
        x_scale="jac", max_nfev=max_nfev, xtol=1e-9, ftol=1e-9, gtol=1e-9,
    )  # fmt: skip
    p, x0_hat = problem.split(sol.x)
    res = problem.residuals(sol.x)
    J = problem.jacobian(sol.x)
    names = tuple(PARAMETERS[i] for i in free_idx)
    return Fit(
        names=names,
        values=dict(zip(PARAMETERS, p.tolist(), strict=True)),
        x0=x0_hat,
        cost=float(np.sum(problem.flat(sol.x) ** 2)),
        samples=int(J.shape[0]),
        jacobian=J,
        residuals=res,
        nfev=int(sol.nfev),
        status=str(sol.message),
        offsets=problem.offsets(sol.x).copy(),
    )


def replay_cost(
    data: Sequence[TrialData],
    values: Mapping[str, float],
    sigma: Array,
    fitted: Sequence[bool] = (True, True, True, True),
) -> tuple[float, int]:
    """Cost and residual count of ``values`` on ``data`` from each trial's first sample."""
    data = tuple(data)
    problem = _Problem(
        Batch.of([d.inputs for d in data]), data, (), tuple(() for _ in data),
        np.asarray(sigma, float), tuple(fitted), parameter_vector(values),
    )  # fmt: skip
    r = problem.flat(np.zeros(0))
    return float(np.sum(r**2)), int(r.size)


def segments(data: Sequence[TrialData], samples: int) -> list[TrialData]:
    """Each trial cut into windows of ``samples`` samples (a shorter tail is dropped
    unless it is the whole trial); a window starts from its first measured sample."""
    out = []
    for d in data:
        n = d.outputs.shape[0]
        if n <= samples:
            out.append(d)
            continue
        for k in range(0, n - samples + 1, samples):
            out.append(
                TrialData(
                    f"{d.name}@{k}", d.t[k : k + samples], d.inputs[k : k + samples - 1],
                    d.outputs[k : k + samples], d.measured, d.speed,
                )
            )  # fmt: skip
    return out


def staged_fit(
    data: Sequence[TrialData],
    free: Sequence[str],
    start: Mapping[str, float],
    sigma: Array,
    horizons: Sequence[float],
    fitted: Sequence[bool] = (True, True, True, True),
    max_nfev: int = 60,
    stride: int = 1,
    fit_initial_state: bool = False,
    speed_sd: Sequence[float] | None = None,
) -> Fit:
    """:func:`output_error_fit` on windows of growing length, then on the whole trials.

    Output error over long trials has many local minima, most of all for an
    open-loop unstable vehicle whose replay drifts away under a poor start. Each
    stage fits windows of ``horizons[i]`` seconds (each from its own measured
    first state, a short-horizon simulation error) and hands its estimate to the
    next; the last stage is the output-error fit over the whole trials.
    """
    values = dict(start)
    dt = float(np.median([d.inputs[0, 2] for d in data]))
    for h in horizons:
        windows = segments(data, max(int(round(h / dt)) + 1, 3))
        values = output_error_fit(
            windows, free, values, sigma, fitted, max_nfev=min(max_nfev, STAGE_NFEV),
            stride=max(stride, STAGE_STRIDE),
        ).values  # fmt: skip
    return output_error_fit(
        data, free, values, sigma, fitted, max_nfev=max_nfev, stride=stride,
        fit_initial_state=fit_initial_state, speed_sd=speed_sd,
    )  # fmt: skip


def held_out_cost(
    data: Sequence[TrialData],
    values: Mapping[str, float],
    sigma: Array,
    fitted: Sequence[bool] = (True, True, True, True),
) -> tuple[float, int]:
    """Cost and residual count of the model ``values`` on trials it was not fitted to.

    Only each trial's initial state is fitted (the model is fixed): from a noisy
    first sample the replay of an open-loop unstable vehicle drifts onto another
    trajectory within seconds, which would score the noise, not the model.
    """
    fit = output_error_fit(data, (), values, sigma, fitted, max_nfev=20, fit_initial_state=True)
    return fit.cost, fit.samples


def linearised_step(
    data: Sequence[TrialData],
    free: Sequence[str],
    values: Mapping[str, float],
    sigma: Array,
    fitted: Sequence[bool] = (True, True, True, True),
    x0: Array | None = None,
) -> tuple[tuple[str, ...], Array, Array]:
    """The Gauss-Newton step from ``values`` (and the initial states ``x0``, shape
    (T, NX), default the first samples) and the sd of the linearised estimate.

    At the truth of noisy trials, ``values + step`` is the estimate of the
    linearised problem (each trial's initial state fitted too) and
    ``step / sd`` is exactly standard normal when the noise is white with the
    given ``sigma``: the coverage a perfect interval would have on those very
    draws, which separates the luck of a few noise seeds from an interval's
    own error. Returns the free names (:data:`PARAMETERS` order), the step and
    the sd.
    """
    data = tuple(data)
    free_idx = tuple(PARAMETERS.index(n) for n in PARAMETERS if n in set(free))
    x0_free = tuple(tuple(i for i in range(NX) if d.measured[i] and fitted[i]) for d in data)
    problem = _Problem(
        Batch.of([d.inputs for d in data]), data, free_idx, x0_free, np.asarray(sigma, float),
        tuple(fitted), parameter_vector(values),
    )  # fmt: skip
    x0 = problem.x0_base if x0 is None else np.asarray(x0, float)
    z = np.concatenate(
        [problem.base[list(free_idx)], *(x0[t, list(i)] for t, i in enumerate(x0_free))]
    )
    J, r = problem.jacobian(z), problem.flat(z)
    cov = np.linalg.pinv(J.T @ J)
    k = len(free_idx)
    step = -(cov @ (J.T @ r))[:k]
    return tuple(PARAMETERS[i] for i in free_idx), step, np.sqrt(np.diag(cov)[:k])
