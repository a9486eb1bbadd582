"""Requirements no controller can meet on a plant, found before any tuning.

On the nominal plant (a vehicle model: the built-in one or an identified one)
and the configured scenarios, each check is a bound that holds for **every**
controller:

- holding the heading against the disturbance takes the rudder
  :func:`~toolbox.requirements.capability.holding` gives: its peak must be within
  the position limit and its rate within the servo's rate limit, else no
  requirement can be met;
- ``final_rudder_p2p_deg`` (``p2p_basis = "total"``): at least the holding
  rudder's peak-to-peak ``2 |D_sine|``;
- ``rudder_rate_rms_deg_s``: at least the holding sine's RMS rate over the steady
  window, ``sqrt(window / duration) |D_sine| omega / sqrt(2)`` over the run;
- ``final_max_abs_error_deg`` in a step scenario: the turn must be over before
  the steady window starts, and no turn is faster than the vehicle's full-rudder
  turn rate and acceleration allow (:func:`~toolbox.requirements.capability.min_turn_time`);
- ``settling_time_s``: likewise, the settling time is at least that turn time.

:func:`check_feasible` raises :class:`InfeasibleError` (exit status 3 from the
command line) with one line listing every infeasible requirement and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from toolbox.config import Config
from toolbox.errors import InfeasibleError
from toolbox.plant.model import SwayYawModel
from toolbox.requirements.capability import TurnCapability, holding, min_turn_time, steady_turn
from toolbox.sim.scenarios import Scenario

__all__ = ["Infeasibility", "InfeasibleError", "check_feasible", "infeasibilities", "last_step"]


@dataclass(frozen=True)
class Infeasibility:
    """One requirement no controller meets: its name, the scenario (or ``None``: all)
    and the plain-sentence reason."""

    requirement: str
    scenario: str | None
    reason: str

    def __str__(self) -> str:
        where = "" if self.scenario is None else f" in {self.scenario}"
        return f"{self.requirement}{where}: {self.reason}"


def infeasibilities(cfg: Config, model: SwayYawModel | None = None) -> list[Infeasibility]:
    """Every requirement of ``cfg`` (active ones, any mode) that no controller can meet
    on ``model`` (default: ``cfg``'s nominal plant) in ``cfg``'s scenarios."""
    model = model or SwayYawModel.from_settings(cfg.plant)
    req, dist = cfg.requirements, cfg.disturbance
    hold = holding(model, dist)
    out: list[Infeasibility] = []
    if hold.peak >= model.delta_max:
        out.append(Infeasibility("all", None, (
            f"holding the heading against the disturbance needs {_deg(hold.peak)} deg of rudder "
            f"(bias {_deg(hold.bias)} + sine {_deg(hold.amplitude)}), beyond the "
            f"{_deg(model.delta_max)} deg limit"
        )))  # fmt: skip
    if hold.rate >= model.rate_max:
        out.append(Infeasibility("all", None, (
            f"holding the heading needs {_deg(hold.rate)} deg/s of rudder rate, beyond the "
            f"servo's {_deg(model.rate_max)} deg/s"
        )))  # fmt: skip
    p2p = math.degrees(2.0 * hold.amplitude)
    if req.p2p_basis == "total" and p2p > req.final_rudder_p2p_deg:
        out.append(Infeasibility("final_rudder_p2p_deg", None, (
            f"holding the heading needs {p2p:.3g} deg of rudder peak-to-peak > "
            f"{req.final_rudder_p2p_deg:g} deg (p2p_basis = 'excess' counts only the rest)"
        )))  # fmt: skip
    window = cfg.metrics.steady_window
    scenarios = [cfg.simulation.available[n] for n in cfg.simulation.scenarios]
    for sc in scenarios:
        rms = math.degrees(hold.rate) / math.sqrt(2.0) * math.sqrt(min(1.0, window / sc.duration))
        if rms > req.rudder_rate_rms_deg_s:
            out.append(Infeasibility("rudder_rate_rms_deg_s", sc.name, (
                f"the holding rudder alone moves at {rms:.3g} deg/s RMS over the run > "
                f"{req.rudder_rate_rms_deg_s:g} deg/s"
            )))  # fmt: skip
    turns = [(sc, last_step(sc)) for sc in scenarios]
    if any(step is not None for _, step in turns):
        full = steady_turn(model, model.delta_max)
        for sc, step in turns:
            if step is not None:
                out += _turn_checks(cfg, sc, step, full)
    return out


def check_feasible(cfg: Config, model: SwayYawModel | None = None) -> None:
    """Raise :class:`InfeasibleError` when :func:`infeasibilities` finds any."""
    found = infeasibilities(cfg, model)
    if found:
        raise InfeasibleError(
            "requirements infeasible on the nominal plant (no controller meets them; "
            f"change the requirement or the scenario): {'; '.join(map(str, found))}"
        )


def last_step(sc: Scenario) -> tuple[float, float] | None:
    """``(size rad, time left s)`` of a scenario's last heading step: a step from 0 at
    t = 0, or a staircase's last switch; ``None`` for a sine or no step."""
    if sc.kind == "step":
        size, start = math.radians(sc.command_deg), 0.0
    elif sc.kind == "staircase":
        levels = [0.0, *sc.levels_deg]
        size, start = math.radians(levels[-1] - levels[-2]), float(sc.switch_times[-1])
    else:
        return None
    return (abs(size), sc.duration - start) if size else None


def _turn_checks(
    cfg: Config, sc: Scenario, step: tuple[float, float], full: TurnCapability
) -> list[Infeasibility]:
    """The final error band and settling time of one step against the fastest turn."""
    size, left = step
    least = min_turn_time(size, full.turn_rate, full.turn_accel)
    req, window = cfg.requirements, cfg.metrics.steady_window
    how = (
        f"a {math.degrees(size):.3g} deg turn takes at least {least:.3g} s on this vehicle "
        f"(full rudder: {_deg(full.turn_rate)} deg/s, {_deg(full.turn_accel)} deg/s^2)"
    )
    out = []
    band = math.radians(req.final_max_abs_error_deg)
    if math.isfinite(band) and size > band and least > left - window:
        out.append(Infeasibility("final_max_abs_error_deg", sc.name, (
            f"{how}, the run leaves {max(left - window, 0.0):.3g} s before its last "
            f"{window:g} s"
        )))  # fmt: skip
    if math.isfinite(req.settling_time_s) and least > req.settling_time_s:
        out.append(Infeasibility("settling_time_s", sc.name, f"{how} > {req.settling_time_s:g} s"))
    return out


def _deg(value: float) -> str:
    """Radians as degrees, 3 significant digits."""
    return f"{float(np.degrees(value)):.3g}"
