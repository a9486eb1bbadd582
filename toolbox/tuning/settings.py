"""``[objective]``, ``[tuning]`` and ``[robust]`` settings: the cost J, how the gains are
searched and over which plants.

Search bounds default to what each law declares (``GainSpec.bounds``); the
super-twisting bounds sit directly in ``[tuning]`` (``lam_bounds`` ..
``wt_bounds``), those of the baselines in ``[tuning.fosmc]`` and ``[tuning.pid]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from toolbox.config_io import require, require_seed
from toolbox.control.fosmc import FirstOrderSMC
from toolbox.control.gains import HasGains, check_search_bounds, default_bounds
from toolbox.control.pid import PID
from toolbox.control.settings import LAWS
from toolbox.control.sosmc import SuperTwisting
from toolbox.optim.registry import BASELINES, OPTIMIZERS
from toolbox.optim.result import NONFINITE_PENALTY

#: Search spaces: ``paper`` (wt alone, super-twisting only) and ``full`` (every gain).
SPACES = ("paper", "full", "reduced")
#: Rules that aggregate the cost over the members of a plant ensemble.
AGGREGATES = ("mean", "worst", "cvar")
#: How the tuning plants meet the tuning noise realisations (``[robust] noise_pairing``).
NOISE_PAIRINGS = ("all", "cycle")
#: Optimizer names ``[tuning] optimizer`` accepts (the six and the random baseline).
TUNABLE_OPTIMIZERS = (*OPTIMIZERS, *BASELINES)

_SOSMC = default_bounds(SuperTwisting)
_FOSMC = default_bounds(FirstOrderSMC)
_PID = default_bounds(PID)


@dataclass(frozen=True)
class ObjectiveSettings:
    """``[objective]``: ``J = mean RMSE (deg) + rho * rudder TV rate (deg/s)``.

    A diverged or non-finite candidate costs ``penalty`` (finite, larger than any
    attainable J: RMSE <= 180 deg and the TV rate is bounded by the rudder).
    """

    rho: float = 0.0
    penalty: float = 1.0e6

    def __post_init__(self) -> None:
        require(0.0 <= self.rho <= 10.0, "objective.rho", self.rho, "0 <= rho <= 10")
        require(
            1.0e5 <= self.penalty <= NONFINITE_PENALTY,
            "objective.penalty",
            self.penalty,
            f"1e5 <= penalty <= {NONFINITE_PENALTY:g}, the optimizers' cost of a non-finite one",
        )


def bounds_of(section: Any, law: HasGains) -> dict[str, tuple[float, float]]:
    """The ``<gain>_bounds`` of ``section`` for every gain of ``law``, by gain name."""
    return {s.name: tuple(getattr(section, f"{s.name}_bounds")) for s in law.gain_specs}


def check_bounds(section: Any, law: HasGains, key: str) -> None:
    """Every ``<gain>_bounds`` of ``section`` is ``[low, high]`` within the gain's range
    (:func:`~toolbox.control.gains.gain_range`: the range every gain obeys)."""
    for spec in law.gain_specs:
        b = getattr(section, f"{spec.name}_bounds")
        check_search_bounds(spec, b, f"{key}.{spec.name}_bounds")


@dataclass(frozen=True)
class FoSMCBounds:
    """``[tuning.fosmc]``: search bounds of the first-order SMC gains ``(lam, k, phi)``."""

    lam_bounds: tuple[float, ...] = _FOSMC["lam"]
    k_bounds: tuple[float, ...] = _FOSMC["k"]
    phi_bounds: tuple[float, ...] = _FOSMC["phi"]

    def __post_init__(self) -> None:
        check_bounds(self, FirstOrderSMC, "tuning.fosmc")


@dataclass(frozen=True)
class PIDBounds:
    """``[tuning.pid]``: search bounds of the PID gains ``(kp, ki, kd)``."""

    kp_bounds: tuple[float, ...] = _PID["kp"]
    ki_bounds: tuple[float, ...] = _PID["ki"]
    kd_bounds: tuple[float, ...] = _PID["kd"]

    def __post_init__(self) -> None:
        check_bounds(self, PID, "tuning.pid")


@dataclass(frozen=True)
class TuningSettings:
    """``[tuning]``: optimizer, search space, budget and bounds of the gains.

    ``paper`` tunes ``wt`` alone (D = 1) with ``lam, mu1, mu2`` fixed at the
    ``[controller.sosmc]`` values (super-twisting only); ``full`` tunes every gain
    of the law (D = 4 for sosmc, 3 for fosmc and pid). The same ``population`` is
    used by every optimizer (a fair comparison). ``lam_bounds`` .. ``wt_bounds``
    bound the super-twisting gains; ``fosmc`` and ``pid`` those of the baselines.
    ``history_limit`` bounds the evaluated candidates a run keeps in memory (the
    first ones; 0 = all); the best-so-far curve and the result are unchanged.
    """

    optimizer: str = "sar"
    space: str = "full"
    budget: int = 2000
    population: int = 20
    seed: int = 0
    history_limit: int = 0
    lam_bounds: tuple[float, ...] = _SOSMC["lam"]
    mu1_bounds: tuple[float, ...] = _SOSMC["mu1"]
    mu2_bounds: tuple[float, ...] = _SOSMC["mu2"]
    wt_bounds: tuple[float, ...] = _SOSMC["wt"]
    fosmc: FoSMCBounds = field(default_factory=FoSMCBounds)
    pid: PIDBounds = field(default_factory=PIDBounds)

    def __post_init__(self) -> None:
        require(
            self.optimizer in TUNABLE_OPTIMIZERS,
            "tuning.optimizer",
            self.optimizer,
            ", ".join(TUNABLE_OPTIMIZERS),
        )
        require(self.space in SPACES, "tuning.space", self.space, ", ".join(SPACES))
        require(self.budget >= 1, "tuning.budget", self.budget, ">= 1")
        require(self.population >= 1, "tuning.population", self.population, ">= 1")
        require_seed("tuning.seed", self.seed)
        require(self.history_limit >= 0, "tuning.history_limit", self.history_limit, ">= 0")
        check_bounds(self, SuperTwisting, "tuning")

    def bounds(self, controller: str = "sosmc") -> dict[str, tuple[float, float]]:
        """Search bounds of every gain of ``controller``, by gain name."""
        require(controller in LAWS, "controller", controller, ", ".join(LAWS))
        section = self if controller == "sosmc" else getattr(self, controller)
        return bounds_of(section, LAWS[controller])


@dataclass(frozen=True)
class RobustSettings:
    """``[robust]``: the plant ensemble J is taken over, and the out-of-sample sizes.

    Attributes
    ----------
    members : int
        Plants drawn from ``[uncertainty]`` for tuning; 0 (default) tunes on the
        nominal plant alone, exactly as without this section.
    aggregate : str
        How the members' costs combine: ``mean``, ``worst`` (largest) or ``cvar``
        (mean of the worst ``cvar_alpha`` share).
    cvar_alpha : float
        Tail share of CVaR, in (0, 1]: the mean of the ``ceil(alpha M)`` largest
        of M costs (1: the mean; ``1 / M``: the worst).
    seed : int
        Seed of every plant draw (tuning members and held-out members are
        separate streams of it; see ``docs/tuning.md``).
    oos_noise_seeds : int
        Fresh noise seeds the winner is re-scored on after tuning (0: no
        out-of-sample scores).
    oos_members : int
        Fresh plants of the re-scoring, drawn from a stream tuning never uses
        (0: the nominal plant only).
    noise_seeds : int
        Sensor-noise realisations the tuning sees, K >= 1: 1 (default) is
        ``[simulation] seed`` alone, as without this key; realisation ``k >= 1``
        is the noise of seed ``simulation.seed + 2000000 + k``.
    noise_pairing : str
        How plants and realisations combine when ``noise_seeds > 1``: ``all``
        (every plant on every realisation, M K cases, K times the simulation
        cost) or ``cycle`` (plant ``m`` on realisation ``m mod K``, M cases, the
        cost of one realisation; at most one realisation per plant is used, see
        :attr:`realisations`).
    screen_members : int
        Pool of further tuning plants (members ``M .. M + P - 1``, each on its own
        tuning noise realisation) on which every restart's winner is checked (0,
        default: one plain run; :mod:`toolbox.tuning.screen`).
    screen_restarts : int
        Restarts the budget is split over when screening (default 3); the one
        whose winner violates the fewest pool plants is kept.
    """

    members: int = 0
    aggregate: str = "mean"
    cvar_alpha: float = 0.25
    seed: int = 0
    oos_noise_seeds: int = 4
    oos_members: int = 4
    noise_seeds: int = 1
    noise_pairing: str = "all"
    screen_members: int = 0
    screen_restarts: int = 3

    @property
    def realisations(self) -> int:
        """Noise realisations the tuning uses: ``noise_seeds``, at most one per plant
        (``max(1, members)``) with ``cycle``."""
        if self.noise_pairing == "cycle":
            return min(self.noise_seeds, max(1, self.members))
        return self.noise_seeds

    def __post_init__(self) -> None:
        require(0 <= self.members <= 1000, "robust.members", self.members, "0 <= members <= 1000")
        require(
            self.aggregate in AGGREGATES, "robust.aggregate", self.aggregate, ", ".join(AGGREGATES)
        )
        require(
            0.0 < self.cvar_alpha <= 1.0, "robust.cvar_alpha", self.cvar_alpha, "0 < alpha <= 1"
        )
        require_seed("robust.seed", self.seed)
        for key in ("oos_noise_seeds", "oos_members"):
            value = getattr(self, key)
            require(0 <= value <= 1000, f"robust.{key}", value, "0 <= value <= 1000")
        k = self.noise_seeds
        require(1 <= k <= 1000, "robust.noise_seeds", k, "1 <= noise_seeds <= 1000")
        pairings = ", ".join(NOISE_PAIRINGS)
        require(
            self.noise_pairing in NOISE_PAIRINGS,
            "robust.noise_pairing",
            self.noise_pairing,
            pairings,
        )
        for key, low in (("screen_members", 0), ("screen_restarts", 1)):
            value = getattr(self, key)
            require(low <= value <= 1000, f"robust.{key}", value, f"{low} <= value <= 1000")
