"""Heading-command scenarios: the paper's set points 1-4 and user-defined ones.

A :class:`Scenario` turns into sampled reference arrays ``psi_d, psi_d_dot,
psi_d_ddot`` (rad, rad/s, rad/s^2). Steps and staircases are piecewise constant
(their derivatives are zero: the impulses of an ideal step are not fed forward);
an optional third-order reference model (Fossen's prefilter) smooths them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.config_io import require, require_real
from toolbox.errors import ConfigError
from toolbox.ops.numeric import SCALAR, Ops

Array = NDArray[np.float64]
KINDS = ("step", "staircase", "sine")
#: Longest scenario, s (and the longest window a metric may take over one).
DURATION_MAX = 3600.0


@dataclass(frozen=True)
class Scenario:
    """One heading-command scenario.

    Attributes
    ----------
    name : str
        Identifier (``setpoint1`` ...); used in logs and output.
    kind : str
        ``step`` (``command_deg`` from t = 0), ``staircase`` (``levels_deg`` switched at
        ``switch_times``), or ``sine`` (``offset_deg + amplitude_deg sin(2 pi t / period)``).
    duration : float
        Run length, s.
    """

    name: str
    kind: str = "step"
    duration: float = 30.0
    command_deg: float = 10.0
    levels_deg: tuple[float, ...] = ()
    switch_times: tuple[float, ...] = ()
    amplitude_deg: float = 0.0
    offset_deg: float = 0.0
    period: float = 20.0

    def __post_init__(self) -> None:
        where = f"scenario '{self.name}'"
        require(self.kind in KINDS, f"{where}.kind", self.kind, ", ".join(KINDS))
        require(
            0.0 < self.duration <= DURATION_MAX,
            f"{where}.duration",
            self.duration,
            f"0 < s <= {DURATION_MAX:g}",
        )
        if self.kind == "staircase":
            if len(self.levels_deg) == 0 or len(self.levels_deg) != len(self.switch_times):
                raise ConfigError(
                    f"{where}: levels_deg and switch_times need the same, non-zero length"
                )
            if list(self.switch_times) != sorted(self.switch_times):
                raise ConfigError(f"{where}.switch_times must be increasing")
        if self.kind == "sine":
            require(self.period > 0.0, f"{where}.period", self.period, "> 0 s")

    @property
    def final_command_deg(self) -> float:
        """The command at the end of the run, deg."""
        return float(np.degrees(command(self, np.array([self.duration], dtype=float))[0]))


def command(s: Scenario, t: Array) -> Array:
    """The raw heading command (rad) at times t (s)."""
    if s.kind == "step":
        return np.full_like(t, math.radians(s.command_deg))
    if s.kind == "staircase":
        idx = np.searchsorted(np.asarray(s.switch_times), t, side="right") - 1
        levels = np.radians(np.asarray(s.levels_deg, dtype=float))
        return np.where(idx >= 0, levels[np.clip(idx, 0, None)], 0.0)
    w = 2.0 * math.pi / s.period
    return math.radians(s.offset_deg) + math.radians(s.amplitude_deg) * np.sin(w * t)


def _sine_derivatives(s: Scenario, t: Array) -> tuple[Array, Array]:
    w = 2.0 * math.pi / s.period
    a = math.radians(s.amplitude_deg)
    return a * w * np.cos(w * t), -a * w * w * np.sin(w * t)


@dataclass(frozen=True)
class Prefilter:
    """Third-order reference model ``wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2))`` (Fossen).

    ``omega`` rad/s, ``zeta`` -. With a finite ``rate_max_deg_s`` (deg/s) or
    ``accel_max_deg_s2`` (deg/s^2) it is the reference model with rate and
    acceleration saturation (Fossen 2021, Handbook of Marine Craft Hydrodynamics
    and Motion Control, section 12.1): the turn it asks for never exceeds what the
    vehicle can do (:func:`prefilter_step`). Both infinite (the default): the
    linear filter.
    """

    enabled: bool = False
    omega: float = 0.5
    zeta: float = 1.0
    rate_max_deg_s: float = math.inf
    accel_max_deg_s2: float = math.inf

    def __post_init__(self) -> None:
        require_real("simulation.prefilter", "omega", self.omega, 0.0, 1e3, open_low=True)
        require_real("simulation.prefilter", "zeta", self.zeta, 0.0, 100.0, open_low=True)
        for key, unit in (("rate_max_deg_s", "deg/s"), ("accel_max_deg_s2", "deg/s^2")):
            value = getattr(self, key)
            require(value > 0.0, f"simulation.prefilter.{key}", value, f"> 0 {unit}, or inf = off")

    @property
    def limits(self) -> tuple[float, float] | None:
        """``(rate_max rad/s, accel_max rad/s^2)``, or ``None`` when both are off."""
        if math.isinf(self.rate_max_deg_s) and math.isinf(self.accel_max_deg_s2):
            return None
        return math.radians(self.rate_max_deg_s), math.radians(self.accel_max_deg_s2)

    def discretise(self, dt: float) -> tuple[Array, Array]:
        """``(Ad (3, 3), Bd (3,))`` of the state ``(psi_d, psi_d_dot, psi_d_ddot)``, the
        command held over each step ``dt`` (s): ``x_{k+1} = Ad x_k + Bd u_k`` (exact)."""
        wn, z = self.omega, self.zeta
        A = np.array([[0, 1, 0], [0, 0, 1], [-(wn**3), -(2 * z + 1) * wn**2, -(2 * z + 1) * wn]])
        B = np.array([0.0, 0.0, wn**3])
        big = np.zeros((4, 4))
        big[:3, :3], big[:3, 3] = A * dt, B * dt
        from scipy.linalg import expm  # only with the prefilter (a fifth of the start-up)

        phi = expm(big)
        return phi[:3, :3], phi[:3, 3]

    def apply(self, raw: Array, dt: float, psi0: float = 0.0) -> tuple[Array, Array, Array]:
        """Filter a sampled command (held between samples, exact discretisation).

        The filter starts at rest at heading ``psi0`` (rad); each step is
        :func:`prefilter_step`.
        """
        Ad, Bd = self.discretise(dt)
        matrices, limits = (Ad.tolist(), Bd.tolist()), self.limits
        out = np.empty((raw.size, 3))
        xk: tuple[float, float, float] = (float(psi0), 0.0, 0.0)
        for k, u in enumerate(raw.tolist()):
            out[k] = xk
            xk = prefilter_step(*matrices, xk, u, limits)
        return out[:, 0], out[:, 1], out[:, 2]


def prefilter_step(
    Ad: Sequence[Sequence[Any]],
    Bd: Sequence[Any],
    x: Sequence[Any],
    u: Any,
    limits: tuple[Any, Any] | None = None,
    ops: Ops = SCALAR,
) -> tuple[Any, Any, Any]:
    """``x_{k+1} = Ad x_k + Bd u_k`` of the prefilter, each row summed left to right.

    Written out in one fixed order for any backend (floats, CasADi symbols with
    ``ops``), so the simulator, :class:`~toolbox.sim.reference_model.ReferenceModel`
    and the exported C round alike. With ``limits = (rate_max, accel_max)`` (rad/s,
    rad/s^2) the new rate is clipped to ``+-rate_max``, the new acceleration to
    ``+-accel_max`` and, while the rate sits at a limit, to 0 in the direction that
    would push it further (so the filter does not wind up)::

        psi_d_dot  = clip(psi_d_dot, -rate_max, rate_max)
        psi_d_ddot = clip(psi_d_ddot, psi_d_dot <= -rate_max ? 0 : -accel_max,
                                      psi_d_dot >= rate_max ? 0 : accel_max)
    """
    a, b, c = (Ad[i][0] * x[0] + Ad[i][1] * x[1] + Ad[i][2] * x[2] + Bd[i] * u for i in range(3))
    if limits is None:
        return a, b, c
    rate, accel = limits
    b = ops.clip(b, -rate, rate)
    c = ops.clip(c, ops.where(b <= -rate, 0.0, -accel), ops.where(b >= rate, 0.0, accel))
    return a, b, c


def reference(s: Scenario, t: Array, prefilter: Prefilter, dt: float) -> tuple[Array, Array, Array]:
    """Sampled reference ``(psi_d, psi_d_dot, psi_d_ddot)`` at times t."""
    raw = command(s, t)
    if prefilter.enabled:
        return prefilter.apply(raw, dt)
    if s.kind == "sine":
        return (raw, *_sine_derivatives(s, t))
    zeros = np.zeros_like(t)
    return raw, zeros, zeros


#: The paper's Fig. 4 set points: heading steps from 0 to 10, 30, 60 and 90 deg, 30 s each.
PAPER_SETPOINTS: dict[str, Scenario] = {
    f"setpoint{i + 1}": Scenario(name=f"setpoint{i + 1}", kind="step", command_deg=c)
    for i, c in enumerate((10.0, 30.0, 60.0, 90.0))
}
