"""Scenarios and a reference model that fit what a vehicle can do.

A heading step the vehicle cannot finish before the steady window judges it is
not a test of the controller. :func:`fit_to_vehicle` takes the nominal plant of a
config (a built-in model or an identified vehicle) and returns the config with

- the reference model's **turn-rate and turn-acceleration limits** from the
  vehicle's own open-loop turn at the manoeuvring rudder (a share ``authority``
  of what is left of the rudder once the disturbance is held:
  ``delta_turn = authority (delta_max - holding peak)``, ``[simulation.fit]``;
  :func:`~toolbox.requirements.capability.steady_turn`), the prefilter switched on;
- every scenario long enough for its step: the limited reference's arrival in
  the settling band, plus ``margin_s`` to settle, plus the metrics' steady window,
  rounded up to a multiple of ``round_s`` (never shorter than configured; a
  built-in set point made longer is renamed ``<name>_fit``, as a custom scenario
  may not take a built-in's name).

The requirements are not changed; :func:`toolbox.requirements.feasible.check_feasible`
says whether the fitted problem is one some controller can solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.requirements.capability import HoldingRudder, TurnCapability, holding, steady_turn
from toolbox.requirements.feasible import InfeasibleError, last_step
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
        The rudder holding the heading against the disturbance.
    turn : TurnCapability
        The vehicle's turn at the manoeuvring rudder (the reference's limits).
    durations : dict of str to (str, float, float)
        Per configured scenario: its fitted name, configured and fitted duration, s.
    """

    config: Config
    holding: HoldingRudder
    turn: TurnCapability
    durations: dict[str, tuple[str, float, float]]

    def summary(self, vehicle: str = "the vehicle") -> str:
        """One line: what the reference may ask and which scenarios grew."""
        d = self.to_dict()
        grown = [
            f"{s['fitted']} {s['fitted_duration_s']:g} s"
            for s in d["scenarios"]
            if s["fitted_duration_s"] != s["duration_s"]
        ]
        return (
            f"scenarios fitted to {vehicle}: the reference turns at most "
            f"{d['turn_rate_deg_s']:.3g} deg/s, {d['turn_accel_deg_s2']:.3g} deg/s^2 (its turn "
            f"with {d['manoeuvring_rudder_deg']:.3g} deg of rudder, "
            f"{d['holding_rudder_deg']:.3g} deg held against the disturbance); "
            f"{', '.join(grown) or 'no scenario longer'}"
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain values (deg, s) for reports and ``--json``."""
        return {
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
    InfeasibleError
        Holding the heading takes the whole rudder (nothing is left to turn with),
        or the vehicle does not turn at the manoeuvring rudder.
    """
    settings = settings or cfg.simulation.fit
    model = SwayYawModel.from_settings(cfg.plant)
    hold = holding(model, cfg.disturbance)
    spare = model.delta_max - hold.peak
    if spare <= 0.0:
        peak, limit = math.degrees(hold.peak), math.degrees(model.delta_max)
        raise InfeasibleError(
            f"cannot fit scenarios to the vehicle: holding the heading takes {peak:.3g} deg "
            f"of its {limit:.3g} deg rudder"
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
    return VehicleFit(replace(cfg, simulation=sim), hold, turn, durations)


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
