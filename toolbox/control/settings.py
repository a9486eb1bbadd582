"""``[controller]`` settings: which law runs, its sample rate, its nominal model and
the gains of every law (``[controller.sosmc]``, ``[controller.fosmc]``,
``[controller.pid]``).

The gain defaults are the ones each law declares in its ``gain_specs`` (one
default per gain); :data:`LAWS` maps a controller name to its law class.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from toolbox.config_io import require
from toolbox.control.base import Array
from toolbox.control.fosmc import DEFAULT_SWITCHING, FirstOrderSMC
from toolbox.control.gains import default_values, gains_to_array
from toolbox.control.pid import PID
from toolbox.control.schedule import check_feedforward, check_schedule
from toolbox.control.sosmc import DISCRETISATIONS, SuperTwisting

#: Law class by controller name.
LAWS: dict[str, type[SuperTwisting] | type[FirstOrderSMC] | type[PID]] = {
    "sosmc": SuperTwisting,
    "fosmc": FirstOrderSMC,
    "pid": PID,
}
CONTROLLERS = tuple(LAWS)

#: Controller sample rates, Hz, and the sample periods they give, s (the step API's
#: ``dt`` and the reference model's obey the same range).
RATE_RANGE_HZ = (0.01, 10000.0)
PERIOD_RANGE = (1.0 / RATE_RANGE_HZ[1], 1.0 / RATE_RANGE_HZ[0])

_SOSMC = default_values(SuperTwisting)
_FOSMC = default_values(FirstOrderSMC)
_PID = default_values(PID)


@dataclass(frozen=True)
class SoSMCGains:
    """Super-twisting gains (eqs. 12-16) and the discretisation of the twisting term.

    ``lam`` 1/s, ``mu1`` rad/s, ``mu2`` rad^0.5 s^0.5, ``wt`` dimensionless;
    ``discretisation`` ``explicit`` (the paper's reading, default) or ``implicit``.
    """

    lam: float = _SOSMC["lam"]
    mu1: float = _SOSMC["mu1"]
    mu2: float = _SOSMC["mu2"]
    wt: float = _SOSMC["wt"]
    discretisation: str = "explicit"

    def __post_init__(self) -> None:
        require(
            self.discretisation in DISCRETISATIONS,
            "controller.sosmc.discretisation",
            self.discretisation,
            ", ".join(DISCRETISATIONS),
        )


@dataclass(frozen=True)
class FoSMCGains:
    """First-order SMC: ``lam`` 1/s, switching gain ``k`` rad, layer ``phi`` rad/s.

    ``schedule``: ``none`` (``k`` a rudder amplitude at any speed, the default) or
    ``speed`` (``k`` the amplitude at ``[controller] design_speed``, scheduled with the
    nominal model's rudder effectiveness, :mod:`toolbox.control.schedule`).
    """

    lam: float = _FOSMC["lam"]
    k: float = _FOSMC["k"]
    phi: float = _FOSMC["phi"]
    switching: str = DEFAULT_SWITCHING
    schedule: str = "none"

    def __post_init__(self) -> None:
        check_schedule("fosmc", self.schedule)


@dataclass(frozen=True)
class PIDGains:
    """PID: ``kp`` (rad/rad), ``ki`` (1/s), ``kd`` (s), their schedule and feed-forward.

    ``schedule``: ``none`` (the default) or ``speed`` (the gains are those of
    ``[controller] design_speed``); ``feedforward``: ``none`` (the default),
    ``reference`` or ``model`` (:mod:`toolbox.control.schedule`).
    """

    kp: float = _PID["kp"]
    ki: float = _PID["ki"]
    kd: float = _PID["kd"]
    schedule: str = "none"
    feedforward: str = "none"

    def __post_init__(self) -> None:
        check_schedule("pid", self.schedule)
        check_feedforward("pid", self.feedforward)


@dataclass(frozen=True)
class ControllerSettings:
    """``[controller]``: which law, its sample rate, and its nominal model.

    ``nominal_scale`` multiplies (C1h, C2h, C3h) of the linearisation, for
    robustness studies; ``use_beta`` feeds the measured sideslip to U_eq.
    ``design_speed`` (m/s) is the speed ``U_design`` at which the gains of a speed-scheduled
    law (``schedule = "speed"``) are expressed: its nominal model's ``C3h_design``.
    """

    kind: str = "sosmc"
    rate_hz: float = 100.0
    use_beta: bool = True
    anti_windup: bool = True
    nominal_scale: tuple[float, ...] = (1.0, 1.0, 1.0)
    design_speed: float = 1.5
    sosmc: SoSMCGains = field(default_factory=SoSMCGains)
    fosmc: FoSMCGains = field(default_factory=FoSMCGains)
    pid: PIDGains = field(default_factory=PIDGains)

    def __post_init__(self) -> None:
        require(self.kind in CONTROLLERS, "controller.kind", self.kind, ", ".join(CONTROLLERS))
        low, high = RATE_RANGE_HZ
        require(
            low <= self.rate_hz <= high,
            "controller.rate_hz",
            self.rate_hz,
            f"{low:g} <= Hz <= {high:g}",
        )
        require(
            len(self.nominal_scale) == 3,
            "controller.nominal_scale",
            self.nominal_scale,
            "three factors for C1h, C2h, C3h",
        )
        require(
            self.nominal_scale[2] > 0, "controller.nominal_scale[2]", self.nominal_scale[2], "> 0"
        )
        require(
            0.0 < self.design_speed <= 10.0,
            "controller.design_speed",
            self.design_speed,
            "0 < speed <= 10 m/s",
        )

    def schedule(self, kind: str | None = None) -> str:
        """The ``schedule`` of law ``kind`` (default ``self.kind``; ``none`` for sosmc)."""
        return getattr(getattr(self, kind or self.kind), "schedule", "none")

    def gains(self, kind: str | None = None) -> dict[str, float]:
        """The configured gains of law ``kind`` (default ``self.kind``), by name."""
        kind = kind or self.kind
        section = getattr(self, kind)
        names = LAWS[kind].gain_names
        return {f.name: getattr(section, f.name) for f in fields(section) if f.name in names}

    def gain_vector(self, kind: str | None = None) -> Array:
        """The configured gains of law ``kind`` in the law's column order, shape (G,)."""
        kind = kind or self.kind
        return gains_to_array(LAWS[kind], self.gains(kind))
