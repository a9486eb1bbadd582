"""The closed-loop step as a CasADi SX function, folded over N steps.

One call of :func:`step_function` advances one candidate by one integration
step, exactly as :func:`toolbox.sim.closed_loop.simulate` does for a batch:
controller sample (zero-order hold every ``hold`` steps), RK4 of the plant,
divergence flagging (:func:`~toolbox.sim.closed_loop.divergence_flag`; state and
integrators reset to zero) and the metric accumulators of :data:`ACCUMULATORS`.

Per-step input rows (:data:`INPUT_ROWS`) come from
:class:`~toolbox.sim.signals.ScenarioSignals`; the per-candidate parameters (the
gains, then :data:`EXTRA_PARAMS`, then the plant, the controller's nominal model
and the disturbance factor of :data:`~toolbox.sim.compiled.plants.CASE_PARAMS`)
ride, unchanged, at the end of the carried vector. Only the structure of the plant
(:class:`~toolbox.sim.compiled.plants.PlantStructure`) and of the law is compiled
in, so one kernel serves any plant.
"""

from __future__ import annotations

import math

import casadi as ca

from toolbox.control.base import HeadingLaw, Measurement, Reference
from toolbox.ops.symbolic import CASADI, ssa_sx
from toolbox.plant.model import rk4
from toolbox.plant.parameters import PlantParameters
from toolbox.sim.closed_loop import divergence_flag
from toolbox.sim.compiled.laws import law_step_sx
from toolbox.sim.compiled.plants import (
    CASE_PARAMS,
    LAW_PARAMS,
    PLANT_PARAMS,
    PlantStructure,
    symbolic_plant,
    with_law_values,
)

SX = ca.SX
DEG = 180.0 / math.pi

#: Rows of the per-step input matrix (shape (len(INPUT_ROWS), N)).
INPUT_ROWS: tuple[str, ...] = (
    "psi_d", "psi_d_dot", "psi_d_ddot", "d0", "d_mid", "d1",
    "noise_psi", "noise_r", "noise_beta", "sample", "k", "w_final", "w_steady", "w_diff",
)  # fmt: skip
#: Input rows that differ between scenarios and noise realisations: each row of a
#: kernel call takes them from its own group of inputs (the other rows depend only
#: on the time grid, the hold and the metric windows, and are shared).
GROUPED_ROWS: tuple[str, ...] = (
    "psi_d", "psi_d_dot", "psi_d_ddot", "d0", "d_mid", "d1", "noise_psi", "noise_r", "noise_beta",
)  # fmt: skip
#: The law's signals a trace kernel records (its ``aux`` entries), after the plant
#: state and the held command (:data:`RECORDS`).
LAW_SIGNALS: tuple[str, ...] = ("e", "e_dot", "x", "nu", "u_eq", "u_st")
#: What a trace kernel records per step: the plant state at t_k, the held command
#: over [t_k, t_k+1) and the law's signals as evaluated at t_k.
RECORDS: tuple[str, ...] = ("v", "r", "psi", "delta", "delta_c", *LAW_SIGNALS)
#: Per-candidate parameters after the gains: step size (deg), start heading (deg),
#: settling band (deg).
EXTRA_PARAMS: tuple[str, ...] = ("step_deg", "psi0_deg", "band_deg")
#: Accumulators after the plant state, controller state and held command.
ACCUMULATORS: tuple[str, ...] = (
    "diverged", "sum_e2", "sum_abs_e", "sum_t_abs_e", "sum_final_e", "max_steady",
    "sum_tv", "sum_rate2", "n_sat", "progress_max", "k10", "k90", "last_out",
    "steady_delta_max", "steady_delta_min", "n_limit",
)  # fmt: skip
#: Initial values of :data:`ACCUMULATORS`.
ACCUMULATOR_START: tuple[float, ...] = (
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -math.inf, -1.0, -1.0, -1.0,
    -math.inf, math.inf, 0.0,
)  # fmt: skip


def grouped_inputs() -> frozenset[int]:
    """Indices of :data:`GROUPED_ROWS` in :data:`INPUT_ROWS`."""
    return frozenset(INPUT_ROWS.index(name) for name in GROUPED_ROWS)


def state_size(law: HeadingLaw) -> int:
    """Length of the carried vector: 4 plant, controller, held command, accumulators,
    then the gains, :data:`EXTRA_PARAMS` and ``CASE_PARAMS`` (constant)."""
    n_params = len(law.gain_names) + len(EXTRA_PARAMS) + len(CASE_PARAMS)
    return 4 + max(1, law.n_states) + 1 + len(ACCUMULATORS) + n_params


def _measurement(plant: PlantParameters, s: SX, u: SX) -> tuple[SX, SX, SX]:
    """Measured ``(psi, r, beta)`` at this step (sensor noise added)."""
    return s[2] + u[6], s[1] + u[7], s[0] / plant.speed + u[8]


def _control(
    plant: PlantParameters, law: HeadingLaw, hold: int, g: SX, s: SX, u: SX
) -> tuple[SX, SX]:
    """Held command and controller state after the (optional) sample of this step."""
    nz = max(1, law.n_states)
    meas = _measurement(plant, s, u)
    delta_c, z_next = law_step_sx(law, g, s[4 : 4 + nz], meas, (u[0], u[1], u[2]))
    if hold == 1:
        return delta_c, z_next
    sample = u[9] > 0.5
    return ca.if_else(sample, delta_c, s[4 + nz]), ca.if_else(sample, z_next, s[4 : 4 + nz])


def _law_signals(plant: PlantParameters, law: HeadingLaw, g: SX, s: SX, u: SX) -> list[SX]:
    """The law's :data:`LAW_SIGNALS` as evaluated at this step (before any hold): the
    same expressions as its command (the emitter computes them once)."""
    gains = [g[i] for i in range(len(law.gain_names))]
    meas, ref = Measurement(*_measurement(plant, s, u)), Reference(u[0], u[1], u[2])
    _, _, aux = law.control(gains, s[4], meas, ref, CASADI)
    return [SX(aux[name]) for name in LAW_SIGNALS]


def _errors_deg(s: SX, u: SX) -> SX:
    """True heading error ``ssa(psi - psi_d)`` in degrees at this step."""
    return ssa_sx(s[2] - u[0]) * DEG


def _accumulate(
    plant: PlantParameters, dt: float, s: SX, a: SX, u: SX, p: SX, delta_c: SX, x_next: list[SX]
) -> list[SX]:
    """Accumulators after step k, from the values recorded at t_k.

    ``s`` is the carried vector at t_k, ``a`` its accumulator part
    (:data:`ACCUMULATORS`), ``u`` the step's inputs, ``p`` the
    :data:`EXTRA_PARAMS` (deg), ``delta_c`` the held command (rad) and ``x_next``
    the plant state at t_k+1 after divergence handling. Errors in degrees.
    """
    err = _errors_deg(s, u)
    abs_err = ca.fabs(err)
    k, w_final, w_steady, w_diff = u[10], u[11] > 0.5, u[12] > 0.5, u[13]
    t = k * dt
    delta_deg = s[3] * DEG
    d_delta = x_next[3] * DEG - delta_deg
    progress = (s[2] * DEG - p[1]) / p[0]
    saturated = ca.fabs(delta_c) >= plant.delta_max
    return [
        a[1] + err * err,
        a[2] + abs_err,
        a[3] + abs_err * t,
        a[4] + ca.if_else(w_final, err, 0.0),
        ca.if_else(w_steady, ca.fmax(a[5], abs_err), a[5]),
        a[6] + ca.fabs(d_delta) * w_diff,
        a[7] + (d_delta / dt) * (d_delta / dt) * w_diff,
        a[8] + ca.if_else(saturated, 1.0, 0.0),
        ca.fmax(a[9], progress),
        ca.if_else(ca.logic_and(a[10] < 0, progress >= 0.1), k, a[10]),
        ca.if_else(ca.logic_and(a[11] < 0, progress >= 0.9), k, a[11]),
        ca.if_else(abs_err > p[2], k, a[12]),
        ca.if_else(w_steady, ca.fmax(a[13], delta_deg), a[13]),
        ca.if_else(w_steady, ca.fmin(a[14], delta_deg), a[14]),
        a[15] + ca.if_else(ca.logic_or(saturated, _rate_limited(plant, s, delta_c)), 1.0, 0.0),
    ]


def _rate_limited(plant: PlantParameters, s: SX, delta_c: SX) -> SX:
    """True when the servo's demanded rate at t_k reaches the rate limit (the limiter
    clips it), as in :func:`toolbox.sim.metrics.limit_mask`; false without a limit."""
    if plant.rate_max is None:
        return SX(0.0)
    delta_c_sat = CASADI.clip(delta_c, -plant.delta_max, plant.delta_max)
    demand = (delta_c_sat - s[3]) / plant.rudder_time_constant
    return ca.fabs(demand) >= plant.rate_max


def step_function(structure: PlantStructure, law: HeadingLaw, dt: float, hold: int) -> ca.Function:
    """``step(s, u) -> s_next`` for one candidate and one integration step.

    Parameters
    ----------
    structure : PlantStructure
        Whether the rate-limit and current terms are compiled in.
    law : HeadingLaw
        Controller law (see :func:`~toolbox.sim.compiled.laws.law_step_sx`); its
        nominal model and rudder limit are replaced by run-time inputs.
    dt : float
        Integration step, s.
    hold : int
        Integration steps per controller sample.

    Returns
    -------
    casadi.Function
        Inputs ``s`` (state_size(law),) and ``u`` (len(INPUT_ROWS),); output
        ``s_next`` like ``s``. The parameters at the end of ``s`` pass through.
    """
    s, u, out, _ = _step_graph(structure, law, dt, hold)
    return ca.Function("closed_loop_step", [s, u], [out], ["s", "u"], ["s_next"])


def trace_function(structure: PlantStructure, law: HeadingLaw, dt: float, hold: int) -> ca.Function:
    """``step(s, u) -> (s_next, rec)``: :func:`step_function` and the :data:`RECORDS`
    of the step (plant state at t_k, held command, the law's signals as evaluated at
    t_k), from which :mod:`toolbox.sim.compiled.traces` builds the traces."""
    s, u, out, (x, delta_c, law_sx, g, plant) = _step_graph(structure, law, dt, hold)
    rec = ca.vertcat(*x, delta_c, *_law_signals(plant, law_sx, g, s, u))
    return ca.Function("closed_loop_trace", [s, u], [out, rec], ["s", "u"], ["s_next", "rec"])


def _step_graph(
    structure: PlantStructure, law: HeadingLaw, dt: float, hold: int
) -> tuple[SX, SX, SX, tuple]:
    """Symbols ``s``, ``u``, the next carried vector and what the records are made of
    (plant state at t_k, held command, the law with its run-time values, gains, plant)."""
    n_s, nz, n_g = state_size(law), max(1, law.n_states), len(law.gain_names)
    s, u = SX.sym("s", n_s), SX.sym("u", len(INPUT_ROWS))
    p = s[n_s - n_g - len(EXTRA_PARAMS) - len(CASE_PARAMS) :]
    case = [p[n_g + len(EXTRA_PARAMS) + i] for i in range(len(CASE_PARAMS))]
    plant = symbolic_plant(structure, case[: len(PLANT_PARAMS)])
    n_plant = len(PLANT_PARAMS)
    law_sx = with_law_values(law, case[n_plant : n_plant + len(LAW_PARAMS)])
    delta_c, z = _control(plant, law_sx, hold, p[:n_g], s, u)
    x = (s[0], s[1], s[2], s[3])
    d = (case[-1] * u[3], case[-1] * u[4], case[-1] * u[5])
    x_new = rk4(plant, x, delta_c, d, dt, CASADI)
    bad = divergence_flag(x_new, delta_c, [z[i] for i in range(nz)], CASADI)
    x_next = [ca.if_else(bad, 0.0, xi) for xi in x_new]
    z_next = ca.if_else(bad, 0.0, z)
    acc = s[4 + nz + 1 :]
    diverged = ca.if_else(ca.logic_or(acc[0] > 0.5, bad), 1.0, 0.0)
    extra = p[n_g : n_g + len(EXTRA_PARAMS)]
    stats = _accumulate(plant, dt, s, acc, u, extra, delta_c, x_next)
    out = ca.vertcat(*x_next, z_next, delta_c, diverged, *stats, p)
    return s, u, out, (x, delta_c, law_sx, p[:n_g], plant)
