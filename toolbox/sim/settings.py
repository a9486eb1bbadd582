"""``[simulation]`` settings: integration step, scenarios, prefilter and noise seed.

(The ``[metrics]`` settings live in :mod:`toolbox.sim.metrics`, ``[sensors]`` in
:mod:`toolbox.sim.signals`.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

from toolbox.config_io import require, require_fields, require_seed
from toolbox.sim.scenarios import PAPER_SETPOINTS, Prefilter, Scenario

#: What ``[simulation.fit] basis`` may name.
FIT_BASES: tuple[str, ...] = ("auto", "box", "nominal")


@dataclass(frozen=True)
class FitSettings:
    """``[simulation.fit]``: how ``--vehicle`` fits the scenarios to the vehicle
    (:func:`toolbox.sim.vehicle_fit.fit_to_vehicle`).

    ``authority``: share of the rudder left after holding the heading that the
    reference's turns may use, in (0, 1]; ``margin_s``: time to settle after the
    reference arrives, before the steady window, s (>= 0); ``round_s``: durations
    are rounded up to a multiple of it, s (> 0); ``basis``: the plant the turn
    limits come from, ``"box"`` (the slowest corner of ``[uncertainty]``: its
    lowest speed and weakest rudder, under its largest disturbance, so that every
    plant a design is tuned and certified on can follow the reference),
    ``"nominal"`` (the nominal plant alone) or ``"auto"`` (``box`` when the tuning
    works on an ensemble of the box, ``[robust] members > 0``, else ``nominal``);
    ``hold_share``: the largest share of the rudder's position limit that holding
    the heading on the basis plant may take, in (0, 1]: a larger disturbance (the
    top of the box's ``disturbance_scale``, or the nominal ``[disturbance]`` with
    the ``nominal`` basis) is scaled down until holding takes that share (1: the
    disturbance is kept, and one the basis plant cannot hold is refused). The
    default 0.8 is what the engineering box asks of the toolbox's REMUS 100 at its
    slowest corner (11.9 of 15 deg at 1 m/s, rudder x0.5, disturbance x2).
    """

    authority: float = 0.7
    margin_s: float = 5.0
    round_s: float = 5.0
    basis: str = "auto"
    hold_share: float = 0.8

    def __post_init__(self) -> None:
        require(
            0.0 < self.authority <= 1.0, "simulation.fit.authority", self.authority, "0 < x <= 1"
        )
        require(self.margin_s >= 0.0, "simulation.fit.margin_s", self.margin_s, ">= 0 s")
        require(self.round_s > 0.0, "simulation.fit.round_s", self.round_s, "> 0 s")
        require(self.basis in FIT_BASES, "simulation.fit.basis", self.basis, " or ".join(FIT_BASES))
        require(
            0.0 < self.hold_share <= 1.0, "simulation.fit.hold_share", self.hold_share, "0 < x <= 1"
        )


@dataclass(frozen=True)
class SimulationSettings:
    """``[simulation]``: step, scenarios, prefilter and seed.

    ``scenarios`` names built-in set points (``setpoint1`` .. ``setpoint4``) or
    entries of ``custom``; ``seed`` drives all sensor noise.
    """

    dt: float = 0.01
    scenarios: tuple[str, ...] = tuple(PAPER_SETPOINTS)
    seed: int = 0
    prefilter: Prefilter = field(default_factory=Prefilter)
    custom: tuple[Scenario, ...] = ()
    fit: FitSettings = field(default_factory=FitSettings)

    def __post_init__(self) -> None:
        require_fields(self, "simulation.")  # replace() skips the loader's type checks
        require(0.0 < self.dt <= 0.1, "simulation.dt", self.dt, "0 < dt <= 0.1 s")
        require_seed("simulation.seed", self.seed)
        require(
            len(self.scenarios) > 0, "simulation.scenarios", self.scenarios, "at least one name"
        )
        names = [s.name for s in self.custom]
        for name in names:
            require(
                name not in PAPER_SETPOINTS and names.count(name) == 1,
                "simulation.custom.name",
                name,
                "unique and not a built-in set point name",
            )
        for s in self.custom:
            require(
                s.duration >= 10 * self.dt,
                f"scenario '{s.name}'.duration",
                s.duration,
                f">= 10 steps of simulation.dt = {self.dt} s",
            )
        known = self.available
        for name in self.scenarios:
            require(name in known, "simulation.scenarios", name, ", ".join(known))

    @property
    def available(self) -> dict[str, Scenario]:
        """Built-in and custom scenarios by name."""
        return {**PAPER_SETPOINTS, **{s.name: s for s in self.custom}}
