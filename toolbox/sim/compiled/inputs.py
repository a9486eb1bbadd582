"""Arrays the compiled kernel takes and the metrics dict it gives back.

Everything here is plain numpy: it turns a :class:`ScenarioSignals` and a batch of
gains into the kernel's input matrices, and the kernel's final carried vectors
into the per-scenario metrics layout of :func:`toolbox.sim.metrics.compute_metrics`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from toolbox.control.base import HeadingLaw
from toolbox.errors import ConfigError
from toolbox.sim.compiled.kernel import ACCUMULATOR_START, ACCUMULATORS, INPUT_ROWS
from toolbox.sim.metrics import METRIC_NAMES, MetricSettings
from toolbox.sim.signals import ScenarioSignals

Array = NDArray[np.float64]
DEG = 180.0 / np.pi
#: Metrics the compiled path cannot accumulate (they need the full rudder trace).
TRACE_ONLY_METRICS: tuple[str, ...] = ("hf_energy_fraction",)


def _windows(n: int, dt: float, s: MetricSettings) -> tuple[Array, Array]:
    """Masks (N,) of the final-error and steady-state windows."""
    n_final = max(1, int(round(s.final_window / dt)))
    n_steady = max(1, int(round(s.steady_window / dt)))
    k = np.arange(n)
    return (k >= n - n_final).astype(float), (k >= n - n_steady).astype(float)


#: Where the signals of a scenario go among :data:`INPUT_ROWS` (the grouped rows).
_REF = slice(INPUT_ROWS.index("psi_d"), INPUT_ROWS.index("psi_d_ddot") + 1)
_DIST = slice(INPUT_ROWS.index("d0"), INPUT_ROWS.index("d1") + 1)
_NOISE = slice(INPUT_ROWS.index("noise_psi"), INPUT_ROWS.index("noise_beta") + 1)
_GRID = slice(INPUT_ROWS.index("sample"), len(INPUT_ROWS))


def _grid_rows(n: int, hold: int, dt: float, s: MetricSettings) -> Array:
    """The rows of the time grid (``sample, k, w_final, w_steady, w_diff``), (5, N)."""
    k = np.arange(n)
    w_final, w_steady = _windows(n, dt, s)
    return np.vstack([(k % hold == 0).astype(float), k.astype(float), w_final, w_steady,
                      (k < n - 1).astype(float)])  # fmt: skip


def signal_stack(signals: Sequence[ScenarioSignals], s: MetricSettings) -> Array:
    """The kernel inputs of G scenario signals on one time grid, one per group.

    Returns the (G, len(INPUT_ROWS), N) view of a C-contiguous (G, N, n_u) block
    (the kernel's memory layout, as :func:`~toolbox.sim.compiled.library.stack_inputs`
    gives), filled in one pass: the grid rows once, each group's reference,
    disturbance and held noise (sample ``k // hold`` at step ``k``) into its place.

    Raises
    ------
    ConfigError
        Signals on different time grids (N, ``dt`` or ``hold``).
    """
    first = signals[0]
    n, hold, dt = first.n_steps, first.hold, first.dt
    if any((sig.n_steps, sig.hold, sig.dt) != (n, hold, dt) for sig in signals):
        raise ConfigError("scenarios of one kernel call must share N, dt and hold")
    block = np.empty((len(signals), n, len(INPUT_ROWS)))
    block[:, :, _GRID] = _grid_rows(n, hold, dt, s).T
    held = np.arange(n) // hold
    for g, sig in enumerate(signals):
        block[g, :, _REF] = sig.ref.T
        block[g, :, _DIST] = sig.dist.T
        block[g, :, _NOISE] = sig.noise[held]
    return block.transpose(0, 2, 1)


def step_inputs(sig: ScenarioSignals, s: MetricSettings) -> Array:
    """Per-step input matrix, shape (len(INPUT_ROWS), N), Fortran order for CasADi."""
    return signal_stack([sig], s)[0]


def initial_states(
    law: HeadingLaw,
    gains: Array,
    x0: Array,
    sig: ScenarioSignals | Sequence[ScenarioSignals],
    s: MetricSettings,
    cases: Array,
) -> Array:
    """Carried vectors at t_0, shape (B, state_size), or (S B, state_size) scenario-major
    for a sequence of S scenarios.

    Plant states ``x0`` (B, 4), zero controller state and held command, the
    accumulator start values, then the gains (B, G), the step size, start heading
    and settling band (deg) and the per-candidate plants ``cases``
    (B, len(CASE_PARAMS), see :func:`~toolbox.sim.compiled.plants.case_matrix`).
    Only the step size and the band depend on the scenario (its final command).
    """
    sigs = [sig] if isinstance(sig, ScenarioSignals) else list(sig)
    B = x0.shape[0]
    nz = max(1, law.n_states)
    start = np.broadcast_to(np.array(ACCUMULATOR_START), (B, len(ACCUMULATOR_START)))
    psi0 = np.degrees(x0[:, 2])
    cols = [x0, np.zeros((B, nz + 1)), start, gains, psi0[:, None], psi0[:, None], psi0[:, None]]
    cols.append(cases)
    one = np.hstack(cols)
    out = np.tile(one, (len(sigs), 1))
    first = 5 + nz + len(ACCUMULATORS) + gains.shape[1]  # the step size's column
    for i, scenario in enumerate(sigs):
        step, band = _step_and_band(scenario.command_deg, psi0, s)
        out[i * B : (i + 1) * B, first] = step
        out[i * B : (i + 1) * B, first + 2] = band
    return out


def _step_and_band(command_deg: float, psi0: Array, s: MetricSettings) -> tuple[Array, Array]:
    """Step size (deg) from the start heading ``psi0`` (deg) and its settling band (deg)."""
    step = command_deg - psi0
    return step, np.maximum(s.settle_fraction * np.abs(step), s.settle_floor_deg)


def metrics_from_final(
    final: Array,
    law: HeadingLaw,
    sig: ScenarioSignals | Sequence[ScenarioSignals],
    x0: Array,
    s: MetricSettings,
) -> tuple[dict[str, Array], NDArray[np.bool_], Array]:
    """Metrics dict (each (R,)), diverged flags (R,) and final states (R, 4).

    ``final`` is the kernel output, shape (R, state_size): R = B rows of one
    scenario, or S B rows (scenario-major) of a sequence of S scenarios on one
    time grid, computed in one pass (each value is the same element-wise
    operation as in a pass per scenario). Metrics that need the whole trace
    (:data:`TRACE_ONLY_METRICS`) are NaN.
    """
    sigs = [sig] if isinstance(sig, ScenarioSignals) else list(sig)
    first = 5 + max(1, law.n_states)
    acc = dict(zip(ACCUMULATORS, final[:, first : first + len(ACCUMULATORS)].T, strict=True))
    n, dt = sigs[0].n_steps, sigs[0].dt
    n_final = min(n, max(1, int(round(s.final_window / dt))))
    tv = acc["sum_tv"]
    out = {
        "rmse_deg": np.sqrt(acc["sum_e2"] / n),
        "iae_deg_s": acc["sum_abs_e"] * dt,
        "itae_deg_s2": acc["sum_t_abs_e"] * dt,
        "final_error_deg": acc["sum_final_e"] / n_final,
        "final_max_abs_error_deg": acc["max_steady"],
        **_step_metrics(acc, sigs, x0, n, dt),
        "rudder_tv_deg": tv,
        "rudder_tv_rate_deg_s": tv / (n * dt),
        "rudder_rate_rms_deg_s": np.sqrt(acc["sum_rate2"] / max(1, n - 1)),
        "saturated_fraction": acc["n_sat"] / n,
        "final_rudder_p2p_deg": acc["steady_delta_max"] - acc["steady_delta_min"],
        "limit_fraction": acc["n_limit"] / n,
        **{name: np.full(tv.shape, np.nan) for name in TRACE_ONLY_METRICS},
    }
    diverged = acc["diverged"] > 0.5
    return {k: out[k] for k in METRIC_NAMES}, diverged, np.ascontiguousarray(final[:, :4])


def _step_metrics(
    acc: dict[str, Array], sigs: Sequence[ScenarioSignals], x0: Array, n: int, dt: float
) -> dict[str, Array]:
    """Rise time, settling time and overshoot from the first/last-index accumulators;
    NaN for every row of a scenario whose rows all have no step."""
    steps = [sig.command_deg - np.degrees(x0[:, 2]) for sig in sigs]
    flat = np.array([bool(np.all(np.abs(st) < 1e-9)) for st in steps])
    no_step = np.repeat(flat, x0.shape[0])
    t10 = np.where(acc["k10"] >= 0, acc["k10"] * dt, np.nan)
    t90 = np.where(acc["k90"] >= 0, acc["k90"] * dt, np.nan)
    last = acc["last_out"]
    settling = np.where(last == n - 1, np.nan, (last + 1) * dt)
    overshoot = np.maximum(acc["progress_max"] - 1.0, 0.0) * 100.0
    out = {"rise_time_s": t90 - t10, "settling_time_s": settling, "overshoot_pct": overshoot}
    if no_step.any():
        out = {k: np.where(no_step, np.nan, v) for k, v in out.items()}
    return out
