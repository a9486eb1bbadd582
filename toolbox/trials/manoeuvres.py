"""Standard manoeuvres on the toolbox's own plant: trials whose truth is known.

Definitions as for the shared trials (their README): every manoeuvre starts at
``t0 = lead`` s of straight running (rudder 0) and its requested rudder passes
a command-side limiter (``limit_rate_deg_s``, ``limit_deg``) at the simulation
rate before the fin servo of the plant.

* ``zigzag`` a/b: rudder +a at t0; when the heading change ``psi - psi(t0)``
  reaches +b the rudder goes to -a, at -b back to +a, and so on (decided on the
  true heading at the simulation rate).
* ``turn``: a rudder step to ``rudder_deg`` at t0, held.
* ``pullout``: ``rudder_deg`` from t0 for ``hold_s``, then 0.
* ``multisine``: ``A sum_k cos(2 pi f_k (t - t0) + phi_k)``, ``f_k`` the
  ``harmonics`` multiples of ``1 / period_s`` from ``f_min_hz`` on, random phases
  (the lowest-crest-factor draw of ``phase_draws`` from the seed), scaled to a
  peak of ``rudder_deg`` over one period.

The plant is :func:`toolbox.plant.model.rk4` at a frozen surge speed, stepped
one sample at a time (the zig-zag needs the heading); the measured signals get
white Gaussian noise of the trials' sigmas, drawn from the seed and the
manoeuvre's name.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from toolbox.config_io import require, require_fields
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel, rk4

Array = NDArray[np.float64]
MANOEUVRES = ("zigzag", "turn", "pullout", "multisine")
#: Manoeuvres whose rudder amplitude is the rudder they run, so it must be one the fin
#: gets (:func:`check_rudder`). A zig-zag a/b's ``a`` is the requested rudder, which
#: the limiter may clip, as in the shared trials' zig-zag 20/20 under a +-15 deg limit.
RUDDER_AMPLITUDE = ("turn", "pullout", "multisine")


@dataclass(frozen=True)
class ManoeuvreNoise:
    """Measurement noise of the logged signals (the shared trials' sigmas)."""

    psi_deg: float = 0.1
    r_deg_s: float = 0.05
    u_m_s: float = 0.01
    v_m_s: float = 0.01
    delta_deg: float = 0.05

    def __post_init__(self) -> None:
        for key in ("psi_deg", "r_deg_s", "u_m_s", "v_m_s", "delta_deg"):
            v = getattr(self, key)
            require(math.isfinite(v) and v >= 0, f"noise.{key}", v, ">= 0")

    def sigmas(self) -> dict[str, float]:
        """Column -> sigma in SI units."""
        return {
            "u": self.u_m_s, "v": self.v_m_s, "r": math.radians(self.r_deg_s),
            "psi": math.radians(self.psi_deg), "delta": math.radians(self.delta_deg),
        }  # fmt: skip


@dataclass(frozen=True)
class Manoeuvre:
    """One manoeuvre (module docstring): kind and parameters.

    Attributes
    ----------
    kind : str
        ``zigzag``, ``turn``, ``pullout`` or ``multisine``.
    rudder_deg : float
        Zig-zag rudder a, turn and pull-out rudder, multisine peak, deg.
    heading_change_deg : float
        Zig-zag switching heading change b, deg.
    duration_s : float
        Length of the manoeuvre after t0, s.
    hold_s : float
        Pull-out: time at ``rudder_deg`` before the rudder returns to 0, s.
    lead_s : float
        Straight running logged before t0, s.
    period_s, f_min_hz, harmonics, phase_seed, phase_draws
        Multisine.
    limit_deg, limit_rate_deg_s : float
        Command-side limiter: position (deg) and rate (deg/s).
    log_dt : float
        Log sample period, s (a multiple of the simulation step).
    """

    kind: str
    rudder_deg: float = 20.0
    heading_change_deg: float = 20.0
    duration_s: float = 120.0
    hold_s: float = 40.0
    lead_s: float = 5.0
    period_s: float = 50.0
    f_min_hz: float = 0.02
    harmonics: int = 25
    phase_seed: int = 5101
    phase_draws: int = 400
    limit_deg: float = 15.0
    limit_rate_deg_s: float = 20.0
    log_dt: float = 0.02
    noise: ManoeuvreNoise = field(default_factory=ManoeuvreNoise)

    def __post_init__(self) -> None:
        require_fields(self)
        require(self.kind in MANOEUVRES, "manoeuvre", self.kind, ", ".join(MANOEUVRES))
        require(0 < abs(self.rudder_deg) <= 45, "rudder_deg", self.rudder_deg, "0 < |a| <= 45")
        require(0 < self.heading_change_deg <= 180, "heading_change_deg",
                self.heading_change_deg, "(0, 180]")  # fmt: skip
        require(0 < self.duration_s <= 3600, "duration_s", self.duration_s, "(0, 3600] s")
        require(0 <= self.lead_s <= 600, "lead_s", self.lead_s, "[0, 600] s")
        require(0 < self.hold_s <= 3600, "hold_s", self.hold_s, "(0, 3600] s")
        if self.kind == "pullout":  # the rudder must return to 0 within the manoeuvre
            back = f"< duration_s = {self.duration_s:g} s, or the rudder never returns to 0"
            require(self.hold_s < self.duration_s, "hold_s", self.hold_s, back)
        require(1 <= self.harmonics <= 500, "harmonics", self.harmonics, "1 to 500")
        require(0 < self.limit_deg <= 45, "limit_deg", self.limit_deg, "(0, 45]")
        require(self.limit_rate_deg_s > 0, "limit_rate_deg_s", self.limit_rate_deg_s, "> 0")
        require(0 < self.log_dt <= 1, "log_dt", self.log_dt, "(0, 1] s")

    @property
    def name(self) -> str:
        """Scenario name, e.g. ``zigzag20-20``, ``turn15``, ``pullout10``, ``multisine5``."""
        a = f"{self.rudder_deg:g}"
        if self.kind == "zigzag":
            return f"zigzag{a}-{self.heading_change_deg:g}"
        return f"{self.kind}{a}"

    def multisine_phases(self) -> Array:
        """The phases: lowest crest factor of ``phase_draws`` draws from ``phase_seed``."""
        rng = np.random.default_rng(self.phase_seed)
        f = self.frequencies()
        t = np.arange(0.0, self.period_s, 0.01)
        best, best_cf = np.zeros(f.size), math.inf
        for _ in range(self.phase_draws):
            phi = rng.uniform(0.0, 2.0 * math.pi, f.size)
            x = np.cos(2.0 * math.pi * f[:, None] * t + phi[:, None]).sum(axis=0)
            cf = float(np.max(np.abs(x)) / np.sqrt(np.mean(x**2)))
            if cf < best_cf:
                best, best_cf = phi, cf
        return best

    def frequencies(self) -> Array:
        """Multisine frequencies, Hz."""
        k0 = max(1, round(self.f_min_hz * self.period_s))
        return np.arange(k0, k0 + self.harmonics) / self.period_s


@dataclass(frozen=True)
class ManoeuvreRun:
    """The true traces of a manoeuvre at the log rate (SI units).

    ``columns`` holds ``t, u, v, r, psi, delta, delta_cmd``.
    """

    manoeuvre: Manoeuvre
    speed: float
    columns: dict[str, Array]

    def measured(self, rng: np.random.Generator) -> dict[str, Array]:
        """The logged signals: truth plus white noise (command exact), in the order
        ``u, v, r, psi, delta``; one draw of every sample of each channel."""
        out = {}
        for col, sigma in self.manoeuvre.noise.sigmas().items():
            x = self.columns[col]
            out[col] = x + sigma * rng.standard_normal(x.size)
        return out


def _requested(m: Manoeuvre, t: float, dpsi: float, state: dict[str, float]) -> float:
    """Requested rudder (rad) at time ``t`` after t0, heading change ``dpsi`` (rad)."""
    a = math.radians(m.rudder_deg)
    if t < 0.0:
        return 0.0
    if m.kind == "turn":
        return a
    if m.kind == "pullout":
        return a if t < m.hold_s else 0.0
    if m.kind == "multisine":
        return state["scale"] * float(np.sum(np.cos(2 * math.pi * state["f"] * t + state["phi"])))
    b = math.radians(m.heading_change_deg)
    if state["sign"] > 0 and dpsi >= b:
        state["sign"] = -1.0
    elif state["sign"] < 0 and dpsi <= -b:
        state["sign"] = 1.0
    return state["sign"] * a


def rudder_limit_deg(m: Manoeuvre, model: SwayYawModel) -> float:
    """The largest rudder the fin gets in ``m`` on ``model``, deg: the smaller of the
    command-side limiter (``m.limit_deg``) and the plant's position limit."""
    return min(m.limit_deg, math.degrees(model.delta_max))


def check_rudder(m: Manoeuvre, model: SwayYawModel, option: str = "rudder_deg") -> None:
    """Refuse a turn, pull-out or multisine whose rudder amplitude is beyond the rudder
    the fin gets (:func:`rudder_limit_deg`): it would run at the limit while its name and
    record said the amplitude. ``option`` names the value in the one-line
    :class:`ConfigError` (``--rudder 30``)."""
    limit = rudder_limit_deg(m, model)
    if m.kind in RUDDER_AMPLITUDE and abs(m.rudder_deg) > limit * (1.0 + 1e-12):
        raise ConfigError(
            f"{option}: beyond the rudder limit, which the command never exceeds "
            f"(allowed for a {m.kind}: 0 < |rudder| <= {limit:.6g} deg)"
        )


def run_manoeuvre(m: Manoeuvre, model: SwayYawModel, dt: float = 0.01) -> ManoeuvreRun:
    """Simulate ``m`` on ``model`` (no disturbance) at step ``dt``; traces at ``m.log_dt``."""
    if not isinstance(m, Manoeuvre):
        raise ConfigError(f"run_manoeuvre: m = {m!r:.40} must be a Manoeuvre")
    if not isinstance(model, SwayYawModel):
        raise ConfigError(f"run_manoeuvre: model = {model!r:.40} must be a toolbox.SwayYawModel")
    ok = isinstance(dt, numbers.Real) and not isinstance(dt, bool) and 0.0 < dt <= 0.1
    require(ok, "run_manoeuvre: dt", dt, "0 < dt <= 0.1 s, simulation.dt's range")
    every = round(m.log_dt / dt)
    require(every >= 1 and abs(every * dt - m.log_dt) < 1e-9, "log_dt", m.log_dt,
            f"a multiple of the simulation step {dt}")  # fmt: skip
    n = round((m.lead_s + m.duration_s) / dt)
    state: dict[str, object] = {"sign": 1.0}
    if m.kind == "multisine":
        f, phi = m.frequencies(), m.multisine_phases()
        tt = np.arange(0.0, m.period_s, dt)
        peak = np.max(np.abs(np.cos(2 * math.pi * f[:, None] * tt + phi[:, None]).sum(axis=0)))
        state |= {"f": f, "phi": phi, "scale": math.radians(m.rudder_deg) / peak}
    lim, rate = math.radians(m.limit_deg), math.radians(m.limit_rate_deg_s) * dt
    x = (0.0, 0.0, 0.0, 0.0)
    cmd = 0.0
    psi0 = 0.0
    rows = np.empty((n // every + 1, 6))
    for k in range(n + 1):
        t = k * dt - m.lead_s
        if abs(t) < 0.5 * dt:
            psi0 = x[2]
        req = _requested(m, t, x[2] - psi0, state)  # type: ignore[arg-type]
        cmd = float(np.clip(cmd + np.clip(np.clip(req, -lim, lim) - cmd, -rate, rate), -lim, lim))
        if k % every == 0:
            rows[k // every] = (k * dt, *x, cmd)
        if k < n:
            nxt = rk4(model, x, cmd, (0.0, 0.0, 0.0), dt)
            x = (float(nxt[0]), float(nxt[1]), float(nxt[2]), float(nxt[3]))
    cols = dict(zip(("t", "v", "r", "psi", "delta", "delta_cmd"), rows.T, strict=True))
    cols["u"] = np.full(rows.shape[0], model.speed)
    return ManoeuvreRun(m, model.speed, cols)
