"""Scenarios and a reference model that fit what a vehicle can do.

A heading step the vehicle cannot finish before the steady window judges it is
not a test of the controller. :func:`fit_to_vehicle` takes the nominal plant of a
config (a built-in model or an identified vehicle) and returns the config with

- the reference model's **turn-rate and turn-acceleration limits** from the
  vehicle's own open-loop turn at the manoeuvring rudder (a share ``authority``
  of what is left of the rudder once the disturbance is held:
  ``delta_turn = authority (delta_max - holding peak)``, ``[simulation.fit]``;
  :func:`~toolbox.requirements.capability.steady_turn`), the prefilter switched on.
  With ``basis = "box"`` (``"auto"``, the default, when the tuning works on an
  ensemble of the box: ``[robust] members > 0``) the vehicle is the slowest corner of the
  ``[uncertainty]`` box (:func:`slowest_plant`: its lowest speed and weakest
  rudder, holding against its largest disturbance): a reference the slowest plant
  of the box cannot follow makes every design fail there, whatever its gains;
- a **disturbance the vehicle can hold**: where holding the heading on the basis
  plant takes more than ``hold_share`` of the rudder, the disturbance it holds
  against (the top of the box's ``disturbance_scale``, or the nominal
  ``[disturbance]``) is scaled down until it takes that share;
- every scenario long enough for its step: the limited reference's arrival in
  the settling band, plus ``margin_s`` to settle, plus the metrics' steady window,
  rounded up to a multiple of ``round_s`` (never shorter than configured; a
  built-in set point made longer is renamed ``<name>_fit``, as a custom scenario
  may not take a built-in's name).

The requirements are not changed; :func:`toolbox.sim.feasible.check_feasible`
says whether the fitted problem is one some controller can solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.plant.uncertainty import RUDDER
from toolbox.requirements.capability import HoldingRudder, TurnCapability, holding, steady_turn
from toolbox.sim.feasible import InfeasibleError, last_step
from toolbox.sim.scenarios import PAPER_SETPOINTS, Scenario, command
from toolbox.sim.settings import FitSettings, SimulationSettings

#: The longest the reference is followed past a step to find its arrival, s.
HORIZON_S = 3600.0


@dataclass(frozen=True)
class VehicleFit:
    """The fitted config and what it rests on (angles in rad).

    Attributes
    ----------
    config : Config
        The fitted config.
    holding : HoldingRudder
        The rudder holding the heading against the disturbance (on the basis plant).
    turn : TurnCapability
        The basis plant's turn at the manoeuvring rudder (the reference's limits).
    durations : dict of str to (str, float, float)
        Per configured scenario: its fitted name, configured and fitted duration, s.
    basis : BasisPlant or None
        The slowest corner of the box the limits come from (``None``: the nominal plant).
    disturbance_factor : float
        Factor the disturbance the basis plant holds against was scaled by (1: kept).
    """

    config: Config
    holding: HoldingRudder
    turn: TurnCapability
    durations: dict[str, tuple[str, float, float]]
    basis: BasisPlant | None = None
    disturbance_factor: float = 1.0

    def summary(self, vehicle: str = "the vehicle") -> str:
        """One line: what the reference may ask and which scenarios grew."""
        d = self.to_dict()
        grown = [
            f"{s['fitted']} {s['fitted_duration_s']:g} s"
            for s in d["scenarios"]
            if s["fitted_duration_s"] != s["duration_s"]
        ]
        corner = self.basis
        where = "its" if corner is None else f"the box's slowest plant ({corner.describe()}):"
        return (
            f"scenarios fitted to {vehicle}: the reference turns at most "
            f"{d['turn_rate_deg_s']:.3g} deg/s, {d['turn_accel_deg_s2']:.3g} deg/s^2 ({where} turn "
            f"with {d['manoeuvring_rudder_deg']:.3g} deg of rudder, "
            f"{d['holding_rudder_deg']:.3g} deg held against the disturbance); "
            f"{self._scaled()}{', '.join(grown) or 'no scenario longer'}"
        )

    def _scaled(self) -> str:
        """What the disturbance cap did, for :meth:`summary` ('' when nothing)."""
        f = self.disturbance_factor
        if f == 1.0:
            return ""
        share = "[simulation.fit] hold_share of the rudder"
        if self.basis is None:
            return f"the disturbance scaled by x{f:.3g} (what {share} holds); "
        lo, hi = self.config.uncertainty.disturbance_scale
        cut = f"[{lo:.3g}, {hi:.3g}] (x{f:.3g}: what {share} holds)"
        return f"the box's disturbance_scale cut to {cut}; "

    def to_dict(self) -> dict[str, Any]:
        """Plain values (deg, s) for reports and ``--json``."""
        corner = self.basis
        return {
            "basis": "nominal" if corner is None else "box",
            "basis_plant": None if corner is None else corner.to_dict(),
            "disturbance_factor": self.disturbance_factor,
            "manoeuvring_rudder_deg": math.degrees(self.turn.delta),
            "holding_rudder_deg": math.degrees(self.holding.peak),
            "turn_rate_deg_s": math.degrees(self.turn.turn_rate),
            "turn_accel_deg_s2": math.degrees(self.turn.turn_accel),
            "scenarios": [
                {"name": name, "fitted": fitted, "duration_s": before, "fitted_duration_s": after}
                for name, (fitted, before, after) in self.durations.items()
            ],
        }


def fit_to_vehicle(cfg: Config, settings: FitSettings | None = None) -> VehicleFit:
    """Fit ``cfg``'s reference model and scenario durations to its nominal plant
    (``settings`` default: ``[simulation.fit]``).

    Raises
    ------
    ConfigError
        The nominal plant's rudder turns it the wrong way (``C3 <= 0``): bad input,
        refused before anything is fitted.
    InfeasibleError
        Holding the heading takes the whole rudder (nothing is left to turn with;
        ``hold_share = 1`` only), or the vehicle does not turn at the manoeuvring
        rudder.
    """
    SwayYawModel.from_settings(cfg.plant).check_rudder_sign()
    settings = settings or cfg.simulation.fit
    corner = slowest_plant(cfg) if fit_basis(cfg, settings) == "box" else None
    if corner is None:
        model, scale = SwayYawModel.from_settings(cfg.plant), 1.0
    else:
        model, scale = corner.model, corner.disturbance_scale
    hold = holding(model, cfg.disturbance, scale)
    factor = 1.0
    if settings.hold_share < 1.0 and hold.peak > settings.hold_share * model.delta_max:
        factor = settings.hold_share * model.delta_max / hold.peak
        cfg, corner = _scale_disturbance(cfg, corner, factor)
        scale = scale if corner is None else corner.disturbance_scale
        hold = holding(model, cfg.disturbance, scale)
    spare = model.delta_max - hold.peak
    if spare <= 0.0:
        peak, limit = math.degrees(hold.peak), math.degrees(model.delta_max)
        on, hint = "", ""
        if corner is not None:
            on = f" on the box's slowest plant ({corner.describe()})"
            hint = (
                " (narrow [uncertainty] speed_range, rudder_scale or disturbance_scale to the "
                "plants the design must hold, or fit to the nominal plant: "
                '[simulation.fit] basis = "nominal")'
            )
        raise InfeasibleError(
            f"cannot fit scenarios to the vehicle: holding the heading{on} takes {peak:.3g} deg "
            f"of its {limit:.3g} deg rudder{hint}"
        )
    turn = steady_turn(model, settings.authority * spare)
    if not turn.turn_rate > 0.0:
        raise InfeasibleError("cannot fit scenarios to the vehicle: it does not turn")
    sim = cfg.simulation
    prefilter = replace(
        sim.prefilter, enabled=True, rate_max_deg_s=math.degrees(turn.turn_rate),
        accel_max_deg_s2=math.degrees(turn.turn_accel),
    )  # fmt: skip
    sim = replace(sim, prefilter=prefilter)
    fitted, durations = _fit_scenarios(cfg, sim, settings)
    custom = {s.name: s for s in sim.custom}
    custom.update({sc.name: sc for sc in fitted})  # a custom one in place, a built-in renamed
    names = tuple(durations[n][0] for n in sim.scenarios)
    sim = replace(sim, custom=tuple(custom.values()), scenarios=names)
    return VehicleFit(replace(cfg, simulation=sim), hold, turn, durations, corner, factor)


def _scale_disturbance(
    cfg: Config, corner: BasisPlant | None, factor: float
) -> tuple[Config, BasisPlant | None]:
    """``cfg`` (and the basis plant) with the disturbance the basis plant holds
    against scaled by ``factor`` (< 1): the top of the box's ``disturbance_scale``
    (its bottom only where it would lie above it), or the nominal ``[disturbance]``."""
    if corner is None:
        d = cfg.disturbance
        dist = replace(d, bias=factor * d.bias, amplitude=factor * d.amplitude)
        return replace(cfg, disturbance=dist), None
    lo, hi = cfg.uncertainty.disturbance_scale
    top = factor * hi
    unc = replace(cfg.uncertainty, disturbance_scale=(min(lo, top), top))
    return replace(cfg, uncertainty=unc), replace(corner, disturbance_scale=top)


@dataclass(frozen=True)
class BasisPlant:
    """The slowest corner of an ``[uncertainty]`` box: the plant at its lowest speed
    with its weakest rudder (hydrodynamic coefficients nominal), and the largest
    disturbance factor it holds against."""

    model: SwayYawModel
    speed: float
    rudder_scale: float
    disturbance_scale: float

    def describe(self) -> str:
        """``0.93 m/s, rudder x0.9, disturbance x2``."""
        return (
            f"{self.speed:.3g} m/s, rudder x{self.rudder_scale:.3g}, "
            f"disturbance x{self.disturbance_scale:.3g}"
        )

    def to_dict(self) -> dict[str, float]:
        """Speed (m/s) and the two factors."""
        return {
            "speed": self.speed,
            "rudder_scale": self.rudder_scale,
            "disturbance_scale": self.disturbance_scale,
        }


def fit_basis(cfg: Config, settings: FitSettings | None = None) -> str:
    """``box`` or ``nominal``: ``settings.basis`` (default ``[simulation.fit]``), with
    ``auto`` resolved to ``box`` when the tuning draws an ensemble (``[robust]
    members > 0``)."""
    basis = (settings or cfg.simulation.fit).basis
    if basis == "auto":
        return "box" if cfg.robust.members > 0 else "nominal"
    return basis


def slowest_plant(cfg: Config) -> BasisPlant:
    """The plant of ``cfg``'s ``[uncertainty]`` box that turns slowest and holds hardest.

    The turn rate grows with the speed and the rudder's effectiveness (about
    ``U`` and ``U^2`` times the rudder factor for the rate and the acceleration),
    and the holding rudder with the disturbance, so the corner is the box's lowest
    speed and rudder factor under its largest disturbance factor. The other
    hydrodynamic factors stay nominal: their effect on the turn is second order,
    and ``[simulation.fit] authority`` keeps a share of the rudder for it.
    """
    unc = cfg.uncertainty
    nominal = SwayYawModel.from_settings(cfg.plant)
    c, rudder = nominal.coefficients, unc.rudder_scale[0]
    weak = replace(c, **{k: getattr(c, k) * rudder for k in RUDDER})
    slow = SwayYawModel.from_settings(replace(cfg.plant, speed=unc.speed_range[0]), weak)
    return BasisPlant(slow, unc.speed_range[0], rudder, unc.disturbance_scale[1])


def _fit_scenarios(
    cfg: Config, sim: SimulationSettings, settings: FitSettings
) -> tuple[list[Scenario], dict[str, tuple[str, float, float]]]:
    """The scenarios that change, and per configured scenario (name, old, new duration)."""
    fitted, durations = [], {}
    for name in sim.scenarios:
        sc = sim.available[name]
        need = _needed(cfg, sim, sc, settings)
        length = max(sc.duration, math.ceil(need / settings.round_s - 1e-9) * settings.round_s)
        if length == sc.duration:
            durations[name] = (name, sc.duration, sc.duration)
            continue
        new_name = f"{name}_fit" if name in PAPER_SETPOINTS else name
        fitted.append(replace(sc, name=new_name, duration=float(length)))
        durations[name] = (new_name, sc.duration, float(length))
    return fitted, durations


def _needed(cfg: Config, sim: SimulationSettings, sc: Scenario, settings: FitSettings) -> float:
    """Least duration of ``sc`` for its last step: the limited reference's arrival in
    the settling band, the margin and the steady window, s (0 without a step)."""
    step = last_step(sc)
    if step is None:
        return 0.0
    size, left = step
    start, pre = sc.duration - left, sim.prefilter
    rate, accel = pre.limits or (math.inf, math.inf)
    m = cfg.metrics
    band = max(m.settle_fraction * size, math.radians(m.settle_floor_deg))
    horizon = size / rate + rate / accel + 20.0 / pre.omega  # a guess, doubled if short
    while True:
        t = np.arange(int(round((start + horizon) / sim.dt)), dtype=np.float64) * sim.dt
        long = replace(sc, duration=float(t[-1] + sim.dt))
        psi_d = pre.apply(command(long, t), sim.dt)[0]
        outside = np.nonzero(np.abs(psi_d - math.radians(long.final_command_deg)) > band)[0]
        if not outside.size or outside[-1] < t.size - 1 or horizon >= HORIZON_S:
            break
        horizon *= 2.0
    arrival = (outside[-1] + 1) * sim.dt if outside.size else start
    return arrival + settings.margin_s + m.steady_window
