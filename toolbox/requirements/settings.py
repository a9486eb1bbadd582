"""``[requirements]``: one upper limit per requirement, reported or enforced."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from toolbox.config_io import require

#: Whether the requirements are only reported or also constrain the tuning.
MODES: tuple[str, ...] = ("report", "enforce")
#: What the ``final_rudder_p2p_deg`` requirement measures: all of the peak-to-peak,
#: or the part beyond what holding the heading against the disturbance needs.
P2P_BASES: tuple[str, ...] = ("total", "excess", "excess_exact")
#: Requirement names, in report order; each is the metric of the same name
#: (:data:`toolbox.sim.metrics.METRIC_NAMES`), limited from above.
REQUIREMENTS: tuple[str, ...] = (
    "overshoot_pct",
    "settling_time_s",
    "final_max_abs_error_deg",
    "final_rudder_p2p_deg",
    "rudder_rate_rms_deg_s",
    "limit_fraction",
)


@dataclass(frozen=True)
class RequirementSettings:
    """``[requirements]``: the limits a deployable design meets (``inf`` = off).

    Every requirement holds per scenario (set point) and per plant: the worst
    value over them must not exceed the limit.

    Attributes
    ----------
    mode : str
        ``report`` (default: the requirements are evaluated and reported, the
        tuning ignores them) or ``enforce`` (the optimizers treat them as
        constraints, by feasibility rules).
    overshoot_pct : float
        Overshoot, % of the step (default 5).
    settling_time_s : float
        Settling time into the ``[metrics]`` band, s (default off).
    final_max_abs_error_deg : float
        Largest |heading error| over the last ``[metrics] steady_window``, deg
        (default 0.5).
    final_rudder_p2p_deg : float
        Rudder peak-to-peak over the last ``steady_window``, deg (default 2: no
        limit cycle).
    rudder_rate_rms_deg_s : float
        RMS rudder rate over the run, deg/s (default 10).
    limit_fraction : float
        Share of steps at the rudder's position or rate limit, 0..1 (default off).
    p2p_basis : str
        ``total`` (default: ``final_rudder_p2p_deg`` limits the whole rudder
        peak-to-peak) or ``excess``: it limits the peak-to-peak beyond what holding
        the heading against the plant's own disturbance needs
        (:func:`toolbox.requirements.need.p2p_need`), i.e. the limit-cycle and
        noise part of the motion, the need taken from the linear sway-yaw model;
        ``excess_exact``: the same with the need of the nonlinear plant
        (:func:`toolbox.requirements.need.holding_p2p_exact`).
    plant_share : float
        Share of the plants of an ensemble on which every requirement must hold,
        in (0, 1] (default 1: every plant). The requirements are met when at
        least ``ceil(plant_share M)`` of the M plants meet all of them.
    tuning_margin : float
        Share of each limit the tuning keeps free, in [0, 1) (default 0): the
        constraint of ``mode = "enforce"`` checks ``limit (1 - tuning_margin)``
        (:meth:`for_tuning`), so that the winner meets the limits with room on
        data tuning never saw. Reports always check the limits themselves.
    """

    mode: str = "report"
    overshoot_pct: float = 5.0
    settling_time_s: float = math.inf
    final_max_abs_error_deg: float = 0.5
    final_rudder_p2p_deg: float = 2.0
    rudder_rate_rms_deg_s: float = 10.0
    limit_fraction: float = math.inf
    p2p_basis: str = "total"
    plant_share: float = 1.0
    tuning_margin: float = 0.0

    def __post_init__(self) -> None:
        require(self.mode in MODES, "requirements.mode", self.mode, " or ".join(MODES))
        require(
            self.p2p_basis in P2P_BASES,
            "requirements.p2p_basis",
            self.p2p_basis,
            " or ".join(P2P_BASES),
        )
        require(
            0.0 < self.plant_share <= 1.0,
            "requirements.plant_share",
            self.plant_share,
            "0 < share <= 1",
        )
        require(
            0.0 <= self.tuning_margin < 1.0,
            "requirements.tuning_margin",
            self.tuning_margin,
            "0 <= margin < 1",
        )
        for name in REQUIREMENTS:
            value = getattr(self, name)
            require(value > 0, f"requirements.{name}", value, "> 0, or inf = off")

    @property
    def enforced(self) -> bool:
        """True when the optimizers must meet the requirements (``mode = "enforce"``)."""
        return self.mode == "enforce"

    def for_tuning(self) -> RequirementSettings:
        """The settings the tuning constraint checks: every limit times
        ``1 - tuning_margin`` (itself when the margin is 0)."""
        if self.tuning_margin == 0.0:
            return self
        keep = 1.0 - self.tuning_margin
        return replace(
            self, tuning_margin=0.0, **{n: getattr(self, n) * keep for n in REQUIREMENTS}
        )

    @property
    def limits(self) -> tuple[float, ...]:
        """The limits in :data:`REQUIREMENTS` order."""
        return tuple(getattr(self, name) for name in REQUIREMENTS)

    @property
    def active(self) -> tuple[str, ...]:
        """Names of the requirements with a finite limit."""
        return tuple(n for n, v in zip(REQUIREMENTS, self.limits, strict=True) if v < math.inf)
