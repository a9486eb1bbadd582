"""Batch closed-loop simulation: B candidates x N steps in one call (numpy reference path).

Fixed-step RK4 for the plant, the controller sampled every ``hold`` steps and held
in between (zero-order hold). The inner loop touches only arrays of shape (B,),
so a compiled kernel with the same inputs (:class:`ScenarioSignals`) can replace it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toolbox.control.base import HeadingLaw, Measurement, Reference, initial_state
from toolbox.ops.numeric import NUMPY, Ops
from toolbox.plant.model import PlantState, SwayYawModel, rk4
from toolbox.plant.parameters import PlantParameters
from toolbox.sim.signals import ScenarioSignals

if TYPE_CHECKING:
    import pandas as pd

Array = NDArray[np.float64]

#: Recorded signals, all (B, N): plant, measurement and controller.
TRACE_NAMES: tuple[str, ...] = (
    "v",
    "r",
    "psi",
    "delta",
    "beta",
    "psi_meas",
    "r_meas",
    "e",
    "e_dot",
    "x",
    "nu",
    "u_eq",
    "u_st",
    "delta_c",
    "delta_c_sat",
)

#: A candidate whose |yaw rate| exceeds this (rad/s) or whose state turns
#: non-finite is flagged as diverged, reset to rest (state and integrators zero, so
#: the numbers stay finite) and penalised; its metrics are not meaningful.
DIVERGENCE_RATE = 20.0


def divergence_flag(x: Sequence[Any], delta_c: Any, z: Sequence[Any], ops: Ops = NUMPY) -> Any:
    """True where a candidate has diverged after a step (see :data:`DIVERGENCE_RATE`).

    The one divergence rule of the numpy path and the compiled kernel.

    Parameters
    ----------
    x : sequence of 4
        Plant state ``(v, r, psi, delta)`` after the step; (B,) arrays or SX.
    delta_c : like ``x[0]``
        Held rudder command, rad.
    z : sequence
        Controller state components (may be empty).
    ops : Ops
        Operation bundle of the backend.

    Returns
    -------
    Condition like ``x[0]``: some value non-finite, or ``|r| > DIVERGENCE_RATE``.
    """
    finite = ops.isfinite(x[0])
    for value in (*x[1:], delta_c, *z):
        finite = ops.logic_and(finite, ops.isfinite(value))
    return ops.logic_or(ops.logic_not(finite), ops.fabs(x[1]) > DIVERGENCE_RATE)


@dataclass(frozen=True)
class Trajectories:
    """Closed-loop traces of a batch for one scenario.

    Attributes
    ----------
    signals : ScenarioSignals
        The inputs (time, reference, disturbance, noise).
    traces : dict of ndarray, each (B, N)
        ``TRACE_NAMES``; values at t_k (commands are those held over [t_k, t_k+1)).
    diverged : ndarray of bool, shape (B,)
        Candidates flagged as diverged.
    final_state : ndarray, shape (B, 4)
        ``[v, r, psi, delta]`` at t_N.
    """

    signals: ScenarioSignals
    traces: dict[str, Array]
    diverged: NDArray[np.bool_]
    final_state: Array

    @property
    def batch(self) -> int:
        """Number of candidates B."""
        return int(self.diverged.size)

    def to_frame(self, candidate: int = 0) -> pd.DataFrame:
        """One candidate's traces as a table: index ``t`` (s), one column per trace
        (:data:`TRACE_NAMES`, SI units) plus the reference ``psi_d`` and the disturbance ``d``."""
        import pandas as pd

        sig = self.signals
        columns = {name: trace[candidate] for name, trace in self.traces.items()}
        columns.update(psi_d=sig.ref[0], d=sig.dist[0])
        return pd.DataFrame(columns, index=pd.Index(sig.t, name="t"))


def simulate(
    model: SwayYawModel | PlantParameters,
    law: HeadingLaw,
    gains: Array,
    sig: ScenarioSignals,
    x0: Array | None = None,
    disturbance_scale: Array | None = None,
) -> Trajectories:
    """Simulate B candidates over one scenario.

    Parameters
    ----------
    model : SwayYawModel or PlantParameters
        The plant; parameters whose fields are (B,) arrays give every candidate
        its own plant (see :func:`toolbox.sim.compiled.plants.stacked_plant`).
    law : HeadingLaw
        The controller law (its ``dt`` must equal ``sig.dt * sig.hold``); its
        nominal model and rudder limit may be (B,) arrays too.
    gains : ndarray, shape (B, G)
        One row of gains per candidate.
    sig : ScenarioSignals
        Reference, disturbance and noise, shared by all candidates.
    x0 : ndarray, shape (B, 4) or (4,), optional
        Initial state; default at rest on heading 0.
    disturbance_scale : ndarray, shape (B,), optional
        Per-candidate factor on the disturbance ``sig.dist``; default none (1).
    """
    gains = law.check_gains(gains)
    B, N, U = gains.shape[0], sig.n_steps, model.speed
    start = np.zeros((B, 4)) if x0 is None else np.broadcast_to(x0, (B, 4)).astype(float)
    x: PlantState = (start[:, 0], start[:, 1], start[:, 2], start[:, 3])
    z = initial_state(law, B)
    out = {name: np.empty((N, B)) for name in TRACE_NAMES}
    diverged = np.zeros(B, dtype=bool)
    delta_c = np.zeros(B)
    aux: dict[str, Array] = {}
    meas = Measurement(x[2], x[1], x[0] / U)
    for k in range(N):
        if k % sig.hold == 0:
            nz = sig.noise[k // sig.hold]
            meas = Measurement(x[2] + nz[0], x[1] + nz[1], x[0] / U + nz[2])
            ref = Reference(sig.ref[0, k], sig.ref[1, k], sig.ref[2, k])
            delta_c, z, aux = law.step(gains, z, meas, ref)
        _record(out, k, x, meas, aux, delta_c, model.delta_max, U)
        x = rk4(model, x, delta_c, _disturbance(sig, k, disturbance_scale), sig.dt)
        bad = divergence_flag(x, delta_c, tuple(z.T))
        if bad.any():
            diverged |= bad
            x = _reset(x, bad)
            z[bad] = 0.0
    traces = {name: np.ascontiguousarray(arr.T) for name, arr in out.items()}
    return Trajectories(sig, traces, diverged, np.stack(x, axis=1))


def _disturbance(sig: ScenarioSignals, k: int, scale: Array | None) -> tuple[Any, Any, Any]:
    """``d`` at t_k, t_k + dt/2 and t_k+1 (rad/s^2), times the per-candidate ``scale`` if given."""
    d0, d_mid, d1 = sig.dist[0, k], sig.dist[1, k], sig.dist[2, k]
    if scale is None:
        return d0, d_mid, d1
    return scale * d0, scale * d_mid, scale * d1


def _reset(x: PlantState, bad: NDArray[np.bool_]) -> PlantState:
    """The state with the ``bad`` candidates set to rest (zero)."""
    v, r, psi, delta = (np.where(bad, 0.0, xi) for xi in x)
    return v, r, psi, delta


def _record(
    out: dict[str, Array],
    k: int,
    x: PlantState,
    meas: Measurement,
    aux: dict[str, Array],
    delta_c: Array,
    delta_max: Any,
    U: Any,
) -> None:
    out["v"][k], out["r"][k], out["psi"][k], out["delta"][k] = x
    out["beta"][k] = x[0] / U
    out["psi_meas"][k], out["r_meas"][k] = meas.psi, meas.r
    for name in ("e", "e_dot", "x", "nu", "u_eq", "u_st"):
        out[name][k] = aux[name]
    out["delta_c"][k] = delta_c
    out["delta_c_sat"][k] = np.clip(delta_c, -delta_max, delta_max)
