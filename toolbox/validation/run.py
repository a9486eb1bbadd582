"""``toolbox.validate``: a design's scenarios through any plant, measured like ``simulate``.

::

    import toolbox
    res = toolbox.validate(my_plant, {"lam": 0.33, "mu1": 0.44, "mu2": 1.96, "wt": 0.22},
                           profile="engineering")
    res.to_frame()          # metrics per scenario, as toolbox.simulate(...).to_frame()
    res.to_dict()           # what `sosmc validate --json` prints
    res.deployable          # every requirement met on this plant

The plant follows :class:`~toolbox.validation.protocol.HeadingPlant`; the loop is
:func:`~toolbox.validation.runner.run_scenario` (``docs/validation.md``).
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from typing import Any

from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.requirements import reported_need
from toolbox.sim.setup import build_closed_loop
from toolbox.sim.trace import Trace
from toolbox.validation.design import resolve_design
from toolbox.validation.faults import check_not_all_held
from toolbox.validation.measure import NEED_SOURCES, NeedRule, scenario_row
from toolbox.validation.protocol import Capabilities, check_plant
from toolbox.validation.result import ValidationResult
from toolbox.validation.runner import LoopInputs, run_scenario


def validate(
    plant: Any,
    design: Any = None,
    profile: str | Config | None = None,
    *,
    config: str | os.PathLike[str] | None = None,
    controller: str | None = None,
    scenarios: str | None = None,
    seed: int | None = None,
    disturbance: bool = True,
    need: str = "data",
    need_method: str = "harmonic",
    logs: str | os.PathLike[str] = "logs",
    name: str | None = None,
) -> ValidationResult:
    """Run a design's scenarios through ``plant`` and measure them as ``simulate`` does.

    Parameters
    ----------
    plant : HeadingPlant
        Any object with ``reset``, ``advance`` and ``output`` (and optionally
        ``set_disturbance``, ``set_current``); see :mod:`toolbox.validation.protocol`.
    design : optional
        ``None`` (the configured gains), gains (array or mapping), a tuning or
        simulation result, or a run reference (:mod:`toolbox.validation.design`).
    profile : str or Config, optional
        ``paper``, ``engineering``, a TOML file or a :class:`~toolbox.config.Config`:
        the scenarios, noise, law settings and requirements (not with a design that
        carries its own config).
    config : path, optional
        A config file laid over ``profile``.
    controller, scenarios, seed : optional
        As for :func:`toolbox.simulate`.
    disturbance : bool
        Apply ``[disturbance]`` through ``plant.set_disturbance`` (default; ``True``
        or ``False``, anything else is refused). A plant
        without that method can only be validated with ``disturbance=False``
        (or a config without a disturbance).
    need : {"data", "model"}
        The rudder's holding need (``p2p_basis = "excess"``): estimated from each
        scenario's recorded rudder (default), or computed on the design's own
        plant model, as ``simulate`` does.
    need_method : {"harmonic", "lowpass"}
        How ``need = "data"`` estimates it (:func:`toolbox.requirements.need.need_from_trace`).
    logs : path
        Where a run reference is looked up.
    name : str, optional
        The plant's label in reports (default: ``plant.name`` or its class name).

    Returns
    -------
    ValidationResult
        The metrics and verdicts per scenario, and the samples on which the
        controller held its command (``faults``: a measurement out of the step API's
        ranges); a scenario with a held sample fails its verdict.

    Raises
    ------
    ConfigError
        A plant missing a required method (one line naming it), an input the plant
        cannot take, bad gains or settings, a ``disturbance`` that is not a bool;
        :class:`~toolbox.errors.PlantError`
        when a method of the plant raises, an output is not finite, or the
        controller held its command on every sample of a scenario (the plant never
        gave a measurement the controller takes).
    """
    if not isinstance(disturbance, bool):  # "no" would be taken as true, 0 as false
        raise ConfigError(f"validate: disturbance = {disturbance!r:.40} must be True or False")
    if need not in NEED_SOURCES:
        raise ConfigError(f"validate: need = {need!r} (allowed: {', '.join(NEED_SOURCES)})")
    caps = check_plant(plant, name)
    found = resolve_design(design, profile, config, controller, scenarios, seed, logs)
    cfg = found.config
    limits = fin_limits(plant, cfg, caps.name)
    inputs = plan_inputs(caps, cfg, disturbance, limits[0])
    rule = _need_rule(cfg, need, need_method, inputs.disturbance)
    loop = build_closed_loop(cfg)
    ctrl = found.controller()
    available = cfg.simulation.available
    trajs, rows, faults, signals = [], [], [], set()
    for sig in loop.signals:
        tr, held = run_scenario(plant, caps, ctrl, sig, available[sig.name], cfg, inputs)
        check_not_all_held(held, caps.name)
        faults.append(held)
        trace = Trace.from_trajectories(tr)
        fin = not math.isnan(tr.traces["delta"][0, 0])
        if not fin:
            trace = replace(trace, delta=tr.traces["delta_c_sat"])
        signals.add("fin" if fin else "command")
        trajs.append(tr)
        rows.append(scenario_row(sig.name, trace, cfg, limits, rule, bool(tr.diverged[0])))
    return ValidationResult(
        plant=caps.name,
        controller=found.kind,
        gains=found.gains,
        seed=cfg.simulation.seed,
        rows=tuple(rows),
        trajectories=trajs,
        config=cfg,
        inputs={"disturbance": inputs.disturbance, "current": inputs.current},
        rudder_signal="fin" if signals == {"fin"} else "command",
        holding_need=rule.source,
        design=found.source,
        faults=tuple(faults),
    )


def plan_inputs(caps: Capabilities, cfg: Config, disturbance: bool, delta_max: float) -> LoopInputs:
    """Which inputs a run gives the plant; an input the design needs and the plant
    cannot take is a one-line :class:`ConfigError` (checked before any run)."""
    dist = cfg.disturbance
    wants = disturbance and (dist.bias != 0.0 or dist.amplitude != 0.0)
    if wants and not caps.disturbance:
        raise ConfigError(
            f"plant {caps.name}: no set_disturbance(d), so the config's yaw disturbance "
            f"(bias {dist.bias:g}, amplitude {dist.amplitude:g} rad/s^2) cannot be applied; "
            "add the method or validate without it (disturbance=False, --no-disturbance)"
        )
    current = cfg.plant.current_speed > 0.0
    if current and not caps.current:
        raise ConfigError(
            f"plant {caps.name}: no set_current(speed, direction), so the config's current "
            f"(plant.current_speed = {cfg.plant.current_speed:g} m/s) cannot be applied"
        )
    return LoopInputs(wants, current, delta_max)


def fin_limits(plant: Any, cfg: Config, label: str) -> tuple[float, float, float]:
    """``(delta_max, rate_max, time_constant)`` for the rudder metrics: the plant's
    attributes of those names where it has them, else the design's ``[plant]``."""
    own = cfg.plant
    defaults = {
        "delta_max": own.delta_max,
        "rate_max": own.rate_max,
        "rudder_time_constant": own.rudder_time_constant,
    }
    out = []
    for key, default in defaults.items():
        value = getattr(plant, key, None)
        value = default if value is None else value
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0
        if not ok or (key != "rate_max" and not math.isfinite(value)):
            raise ConfigError(f"plant {label}: {key} = {value!r} is out of range (allowed: > 0)")
        out.append(float(value))
    return out[0], out[1], out[2]


def _need_rule(cfg: Config, need: str, method: str, disturbed: bool) -> NeedRule:
    """The holding-need rule of a validation (:class:`~toolbox.validation.measure.NeedRule`)."""
    if need == "data":
        return NeedRule(method=method)
    dist = cfg.disturbance if disturbed else replace(cfg.disturbance, bias=0.0, amplitude=0.0)
    model = SwayYawModel.from_settings(cfg.plant)  # the need as simulate reports it
    return NeedRule(value=reported_need(cfg.requirements, model, dist))
