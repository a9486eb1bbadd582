"""From a :class:`~toolbox.config.Config` to a ready closed loop, and batch evaluation.

:class:`ClosedLoop` bundles the plant, the controller law and the sampled inputs
of every scenario (built once, reused for every batch of candidates).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.config import Config, require_config
from toolbox.control.base import Array, HeadingLaw
from toolbox.control.factory import default_gains, make_law
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.resources import check_memory
from toolbox.sim.closed_loop import TRACE_NAMES, Trajectories, simulate
from toolbox.sim.metrics import compute_metrics, rudder_limits
from toolbox.sim.signals import ScenarioSignals, make_signals, sensor_noise

if TYPE_CHECKING:
    from toolbox.plant.nomoto import LinearAnalysis


@dataclass(frozen=True)
class ClosedLoop:
    """Plant + law + per-scenario inputs for one configuration."""

    config: Config
    model: SwayYawModel
    law: HeadingLaw
    signals: tuple[ScenarioSignals, ...]

    @property
    def default_gains(self) -> Array:
        """The configured gains of this law, shape (G,)."""
        return default_gains(self.config.controller, self.law.name)

    def simulate(self, gains: Array) -> list[Trajectories]:
        """Simulate a batch of gains (B, G) over every scenario (refused up front when
        the traces would not fit in memory, :func:`check_trace_memory`)."""
        gains = self.law.check_gains(gains)
        check_trace_memory(self.config, len(gains))
        return [simulate(self.model, self.law, gains, sig) for sig in self.signals]

    def metrics(self, trajectories: list[Trajectories]) -> list[dict[str, Array]]:
        """Metrics (each (B,)) for every scenario."""
        limits = rudder_limits(self.model)
        return [compute_metrics(tr, self.config.metrics, *limits) for tr in trajectories]


def scenario_names(known: Mapping[str, Any], names: Any) -> tuple[str, ...]:
    """``names`` (one name, or a list of them) as a tuple of names of ``known`` (the
    built-in and custom scenarios), each once; a one-line :class:`ConfigError` otherwise."""
    names = (names,) if isinstance(names, str) else names
    ok = isinstance(names, (list, tuple)) and len(names) > 0
    ok = ok and all(isinstance(n, str) and n in known for n in names)
    if not ok or len(set(names)) != len(names):
        shown = repr(names) if len(repr(names)) <= 60 else f"a {type(names).__name__}"
        raise ConfigError(
            f"scenarios = {shown}: expected a scenario name or a list of distinct names "
            f"(allowed: {', '.join(known)})"
        )
    return tuple(names)


def scenario_rng(seed: int, name: str) -> np.random.Generator:
    """The noise generator of scenario ``name``: keyed by the run seed and the name,
    so adding a scenario never changes the noise of another."""
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def build_closed_loop(
    cfg: Config, controller: str | None = None, scenarios: tuple[str, ...] | None = None
) -> ClosedLoop:
    """Build the closed loop for ``cfg`` (optionally another controller or scenario list)."""
    cfg = require_config(cfg, "build_closed_loop")
    sim = cfg.simulation
    names = sim.scenarios if scenarios is None else scenario_names(sim.available, scenarios)
    model = SwayYawModel.from_settings(cfg.plant)
    law = make_law(cfg.controller, model, controller)
    available = sim.available
    signals = tuple(
        make_signals(
            available[n],
            sim.dt,
            cfg.hold,
            sim.prefilter,
            cfg.disturbance,
            cfg.sensors,
            model.speed,
            scenario_rng(sim.seed, n),
        )
        for n in names
    )
    return ClosedLoop(cfg, model, law, signals)


def reseeded(loop: ClosedLoop, cfg: Config, controller: str | None = None) -> ClosedLoop:
    """``build_closed_loop(cfg, controller)`` for a ``cfg`` that differs from
    ``loop.config`` in ``[simulation] seed`` alone (another noise realisation of the
    same plant, law and scenarios), bit for bit: ``loop``'s plant, law, references
    and disturbances (none depends on the seed) with the sensor noise drawn from
    the new seed (:func:`scenario_rng`: a scenario's signals are named as its key).
    Any other difference builds the closed loop afresh."""
    same = replace(cfg, simulation=loop.config.simulation) == loop.config
    same = same and tuple(s.name for s in loop.signals) == tuple(cfg.simulation.scenarios)
    if not same or (controller or cfg.controller.kind) != loop.law.name:
        return build_closed_loop(cfg, controller)
    seed, sensors, speed = cfg.simulation.seed, cfg.sensors, loop.model.speed
    signals = tuple(
        replace(s, noise=sensor_noise(len(s.noise), sensors, speed, scenario_rng(seed, s.name)))
        for s in loop.signals
    )
    return ClosedLoop(cfg, loop.model, loop.law, signals)


def check_trace_memory(cfg: Config, batch: int, steps: int | None = None) -> None:
    """Refuse up front a simulation whose traces would not fit in memory.

    The estimate is ``batch`` candidates x ``steps`` (default: the longest
    scenario of ``cfg`` over ``simulation.dt``) x every trace, float64.
    """
    sim = cfg.simulation
    if steps is None:
        steps = max(math.ceil(sc.duration / sim.dt) for sc in sim.available.values())
    estimate = 8.0 * batch * steps * (len(TRACE_NAMES) + 4)
    check_memory(estimate, f"{batch} candidate(s) x {steps:.3g} steps (simulation.dt = {sim.dt!r})")


def linearise(cfg: Config | SwayYawModel | None = None) -> LinearAnalysis:
    """:func:`toolbox.plant.nomoto.linearise` of a model, or of the plant ``cfg``'s
    ``[plant]`` builds (``None``: the built-in defaults); the front door's
    ``toolbox.linearise``."""
    from toolbox.plant.nomoto import linearise as linearise_model

    if isinstance(cfg, SwayYawModel):
        return linearise_model(cfg)
    return linearise_model(SwayYawModel.from_settings(require_config(cfg, "linearise").plant))
