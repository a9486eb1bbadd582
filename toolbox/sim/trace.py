"""A recorded heading trace, whatever made it: the input of the metrics.

:class:`Trace` holds time, heading, reference, rudder and rudder command of B
runs on one uniform time grid. The toolbox's simulators give one with
:meth:`Trace.from_trajectories` (the same arrays), a foreign simulator, a trial
log or plain arrays with :meth:`Trace.from_arrays` (checked: one-line
:class:`~toolbox.errors.ConfigError` naming the signal). :mod:`toolbox.sim.metrics`
measures every one with the same code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError
from toolbox.sim.closed_loop import Trajectories

Array = NDArray[np.float64]

#: Relative tolerance on the sample spacing of a recorded trace (uniform grid).
GRID_RTOL = 1e-6


@dataclass(frozen=True)
class Trace:
    """B heading traces on one uniform time grid: what the metrics measure.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s, ``t[k] = t[0] + k dt``.
    dt : float
        Sample period, s.
    psi : ndarray, shape (B, N)
        True heading, rad, continuous (not wrapped).
    psi_d : ndarray, shape (N,) or (B, N)
        Reference heading, rad.
    delta : ndarray, shape (B, N)
        Rudder (fin) angle, rad.
    delta_c : ndarray, shape (B, N)
        Rudder command held over ``[t_k, t_k+1)``, rad.
    command_deg : float
        The final heading command, deg: the target of the step metrics.
    """

    t: Array
    dt: float
    psi: Array
    psi_d: Array
    delta: Array
    delta_c: Array
    command_deg: float

    @property
    def n_steps(self) -> int:
        """Number of samples N."""
        return int(self.t.size)

    @classmethod
    def from_trajectories(cls, traj: Trajectories) -> Trace:
        """The trace of a simulator's :class:`~toolbox.sim.closed_loop.Trajectories`
        (the same arrays, not copies)."""
        sig, tr = traj.signals, traj.traces
        psi, delta, delta_c = tr["psi"], tr["delta"], tr["delta_c"]
        return cls(sig.t, sig.dt, psi, sig.ref[0], delta, delta_c, sig.command_deg)

    @classmethod
    def from_arrays(
        cls,
        t: Any,
        psi: Any,
        psi_d: Any,
        delta: Any,
        delta_c: Any = None,
        command_deg: float | None = None,
    ) -> Trace:
        """A trace from plain arrays (SI units: s, rad), checked.

        Parameters
        ----------
        t : array_like, shape (N,)
            Sample times, s, uniformly spaced (relative tolerance :data:`GRID_RTOL`).
        psi, delta : array_like, shape (N,) or (B, N)
            Heading and rudder angle, rad.
        psi_d : array_like, shape (N,) or (B, N)
            Reference heading, rad.
        delta_c : array_like, optional
            Rudder command, rad; default ``delta`` (a log without the command).
        command_deg : float, optional
            Target of the step metrics, deg; default the last ``psi_d``.

        Raises
        ------
        ConfigError
            Fewer than two samples, a non-uniform or non-increasing time grid,
            shapes that disagree, or non-finite times.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        if t.size < 2:
            raise ConfigError(f"trace: t has {t.size} sample(s), need at least 2")
        if not np.all(np.isfinite(t)):
            raise ConfigError("trace: t holds a non-finite time")
        steps = np.diff(t)
        dt = float((t[-1] - t[0]) / (t.size - 1))
        if dt <= 0 or np.abs(steps - dt).max() > GRID_RTOL * dt:
            k = int(np.argmax(np.abs(steps - dt)))
            raise ConfigError(
                f"trace: t is not a uniform, increasing grid (step {float(steps[k]):.6g} s at "
                f"t = {float(t[k]):.6g} s, mean step {dt:.6g} s); resample it first"
            )
        rows = {"psi": psi, "psi_d": psi_d, "delta": delta}
        rows["delta_c"] = delta if delta_c is None else delta_c
        arrays = {name: _rows(name, value, t.size) for name, value in rows.items()}
        batch = {a.shape[0] for name, a in arrays.items() if name != "psi_d"}
        if len(batch) != 1 or arrays["psi_d"].shape[0] not in (1, *batch):
            shapes = ", ".join(f"{n} {a.shape}" for n, a in arrays.items())
            raise ConfigError(f"trace: the signals' batch sizes differ ({shapes})")
        psi_d = arrays["psi_d"]
        if command_deg is None:
            command_deg = float(np.degrees(psi_d[0, -1]))
        return cls(
            t, dt, arrays["psi"], psi_d[0] if psi_d.shape[0] == 1 else psi_d,
            arrays["delta"], arrays["delta_c"], float(command_deg),
        )  # fmt: skip


def _rows(name: str, value: Any, n: int) -> Array:
    """``value`` as (B, N) float rows; a one-line error when its length is not ``n``."""
    arr = np.asarray(value, dtype=float)
    arr = arr[None, :] if arr.ndim == 1 else arr
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ConfigError(f"trace: {name} has shape {np.shape(value)}, expected ({n},) or (B, {n})")
    return arr


def as_trace(data: Trajectories | Trace) -> Trace:
    """A :class:`Trace` of ``data`` (itself, or the traces of a simulator's run)."""
    return data if isinstance(data, Trace) else Trace.from_trajectories(data)
