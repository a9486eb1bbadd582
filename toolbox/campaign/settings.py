"""``[campaign]`` settings: the comparison campaign's size, studies and their ranges,
and the names of the campaign's space choices."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from toolbox.config_io import require
from toolbox.errors import ConfigError
from toolbox.optim.registry import BASELINES, OPTIMIZERS
from toolbox.plant.uncertainty import PlantUncertainty
from toolbox.tuning.settings import SPACES, TuningSettings

#: Values of ``[campaign] infeasible_rank``.
INFEASIBLE_RANKS = ("auto", "violation", "cost")

#: The robustness study's box by default (the first release's study): every coefficient
#: but ``m`` and ``Izz`` times its own factor in 1 +- 0.3, the rudder's two included.
STUDY_BOX = PlantUncertainty(coef_scale=(0.7, 1.3), rudder_scale=(0.7, 1.3), rudder_factor="each")
#: The ``[campaign]`` keys that ``[campaign.uncertainty]`` replaced, and what to write instead.
REPLACED_KEYS = {
    "coef_spread": "coef_scale = [1 - s, 1 + s], rudder_scale = [1 - s, 1 + s], "
    'rudder_factor = "each"',
    "speed_range": "speed_range",
    "disturbance_scale": "disturbance_scale",
}

#: Campaign spaces by CLI name.
SPACE_CHOICES: dict[str, tuple[str, ...]] = {
    "paper": ("paper",),
    "full": ("full",),
    "reduced": ("reduced",),
    "both": ("paper", "full"),
    "all": SPACES,
}


@dataclass(frozen=True)
class CampaignSettings:
    """The comparison campaign (SPEC 3-4, the paper's Fig. 4).

    Attributes
    ----------
    optimizers : tuple of str
        Optimizers compared (default: all six, SAR first).
    seeds : int
        Independent runs per optimizer and space (seeds ``0 .. seeds - 1``).
    spaces : tuple of str
        Search spaces (``paper``, ``full``, ``reduced``; default the first two).
    budget, population : int
        FEs and population of every run; ``0`` takes the ``[tuning]`` values.
    workers : int
        Worker processes of the local pool.
    robust_draws : int
        Monte Carlo draws of the robustness study (0 skips it).
    uncertainty : PlantUncertainty
        The box the robustness study draws its plants from (``[campaign.uncertainty]``,
        the keys and checks of ``[uncertainty]``; default :data:`STUDY_BOX`).
    success_error_deg : float
        A draw succeeds when the largest |e| of the steady window stays below this, deg.
    chattering : bool
        Run the chattering comparison (SoSMC vs first-order SMC and PID).
    quick_seeds, quick_budget, quick_draws : int
        What ``--quick`` uses instead of ``seeds``, ``budget`` and ``robust_draws``.
    baselines : tuple of str
        Calibration rows (default: random search), tuned like the optimizers and
        reported beside them, outside the comparison's tests.
    budget_ladder : tuple of int
        Extra budgets (FEs) at which every run is repeated (e.g. 200, 1000,
        2000); empty: none (see :mod:`toolbox.campaign.ladder`).
    equivalence_margin : float
        Equivalence margin of the paired comparisons, a share of the compared
        quantity (J, or the total violation of infeasible designs): two
        optimizers are ``equivalent`` when the equivalence test (TOST) puts
        their per-seed difference inside +-margin (0.001 = 0.1 %; see
        :mod:`toolbox.campaign.verdicts`).
    infeasible_rank : str
        What orders two infeasible winners (:mod:`toolbox.campaign.ranking`):
        ``violation`` (total violation), ``cost`` (J) or ``auto`` (violation when
        ``[requirements] mode = "enforce"``, J when the requirements are only
        reported). A feasible winner always ranks above an infeasible one.
    seed : int
        Seed of the campaign's own random draws: the permutation tests
        (the tuning runs use the seeds ``0 .. seeds - 1``).
    permutations : int
        Random permutations of a Friedman test that is not enumerated exactly.
    exact_permutations : int
        A Friedman test over k optimizers and n seeds is exact (over every one of
        the ``(k!)^n`` rank assignments, enumerating ``(k!)^(n-1)`` of them with
        the first seed fixed) when ``(k!)^(n-1)`` is at most this.
    """

    optimizers: tuple[str, ...] = tuple(OPTIMIZERS)
    seeds: int = 30
    spaces: tuple[str, ...] = SPACE_CHOICES["both"]
    budget: int = 0
    population: int = 0
    workers: int = 2
    robust_draws: int = 40
    uncertainty: PlantUncertainty = field(default_factory=lambda: STUDY_BOX)
    success_error_deg: float = 2.0
    chattering: bool = True
    quick_seeds: int = 3
    quick_budget: int = 200
    quick_draws: int = 4
    baselines: tuple[str, ...] = tuple(BASELINES)
    budget_ladder: tuple[int, ...] = ()
    equivalence_margin: float = 0.001
    infeasible_rank: str = "auto"
    seed: int = 0
    permutations: int = 9999
    exact_permutations: int = 1_000_000

    def __post_init__(self) -> None:
        allowed = ", ".join(OPTIMIZERS)
        require(len(self.optimizers) > 0, "campaign.optimizers", self.optimizers, allowed)
        for name in self.optimizers:
            if name not in OPTIMIZERS:
                raise ConfigError(f"unknown optimizer '{name}' (allowed: {allowed})")
        require(
            len(set(self.optimizers)) == len(self.optimizers),
            "campaign.optimizers",
            self.optimizers,
            "each name once",
        )
        for name in self.baselines:
            if name not in BASELINES:
                raise ConfigError(f"unknown baseline '{name}' (allowed: {', '.join(BASELINES)})")
        for b in self.budget_ladder:
            require(b >= 1, "campaign.budget_ladder", self.budget_ladder, "FEs >= 1")
        require(self.seeds >= 1, "campaign.seeds", self.seeds, ">= 1")
        require(len(self.spaces) > 0, "campaign.spaces", self.spaces, ", ".join(SPACES))
        for s in self.spaces:
            require(s in SPACES, "campaign.spaces", s, ", ".join(SPACES))
        require(self.budget >= 0, "campaign.budget", self.budget, ">= 0 (0 = [tuning])")
        require(self.population >= 0, "campaign.population", self.population, ">= 0")
        require(self.workers >= 1, "campaign.workers", self.workers, ">= 1")
        require(self.robust_draws >= 0, "campaign.robust_draws", self.robust_draws, ">= 0")
        require(
            isinstance(self.uncertainty, PlantUncertainty),
            "campaign.uncertainty",
            type(self.uncertainty).__name__,
            "a PlantUncertainty ([campaign.uncertainty] table)",
        )
        require(
            self.success_error_deg > 0,
            "campaign.success_error_deg",
            self.success_error_deg,
            "> 0 deg",
        )
        for key in ("quick_seeds", "quick_budget"):
            require(getattr(self, key) >= 1, f"campaign.{key}", getattr(self, key), ">= 1")
        require(self.quick_draws >= 0, "campaign.quick_draws", self.quick_draws, ">= 0")
        require(
            0.0 <= self.equivalence_margin < 1.0,
            "campaign.equivalence_margin",
            self.equivalence_margin,
            "0 <= margin < 1 (a share of J)",
        )
        require(
            self.infeasible_rank in INFEASIBLE_RANKS,
            "campaign.infeasible_rank",
            self.infeasible_rank,
            ", ".join(INFEASIBLE_RANKS),
        )
        require(self.seed >= 0, "campaign.seed", self.seed, ">= 0")
        require(self.permutations >= 99, "campaign.permutations", self.permutations, ">= 99")
        require(
            self.exact_permutations >= 0,
            "campaign.exact_permutations",
            self.exact_permutations,
            ">= 0 (0: never exact)",
        )

    def resolved(self, tuning: TuningSettings, quick: bool = False) -> CampaignSettings:
        """Budget and population filled from ``[tuning]``; ``quick`` sizes applied."""
        out = replace(
            self,
            budget=self.budget or tuning.budget,
            population=self.population or tuning.population,
        )
        if quick:
            out = replace(
                out, seeds=self.quick_seeds, budget=self.quick_budget, robust_draws=self.quick_draws
            )
        return out
