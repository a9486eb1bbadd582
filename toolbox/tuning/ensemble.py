"""Plant ensembles for robust tuning and out-of-sample scores, and how costs aggregate.

An ensemble is M plants drawn from the ``[uncertainty]`` box
(:meth:`~toolbox.plant.uncertainty.PlantUncertainty.draw`). Member ``i`` of
stream ``s`` draws from ``np.random.default_rng([seed, s, i])`` with ``seed`` the
``[robust] seed``: :data:`TUNING_STREAM` for the members tuning sees,
:data:`HELD_OUT_STREAM` for the fresh plants of the out-of-sample scores, so the
two sets never share a draw, and adding a member never changes another. Each
member's controller keeps its nominal model (the nominal coefficients) at the
drawn speed (the speed is measured; the coefficients are not).

A batch of B candidates on M members is one simulator call of B M rows,
candidate-major (row ``b M + m`` is candidate ``b`` on member ``m``), each row
with its own :class:`~toolbox.sim.compiled.PlantCase`; every row sees the same
noise (common random numbers).

With ``[robust] noise_seeds = K > 1`` the tuning also varies the sensor-noise
realisation: each *case* of the ensemble is a plant on one of K noise
realisations (:func:`noise_cases`), either every plant on every realisation
(``noise_pairing = "all"``, M K cases) or plant ``m`` on realisation ``m mod K``
(``"cycle"``, M cases). On the compiled path every row of a call takes its
scenario's and realisation's inputs from its own group, so all cases (plants and
realisations) and all scenarios of a batch run in one kernel call
(:meth:`~toolbox.sim.compiled.CompiledSimulator.run_rows`); the numpy path runs
one call per realisation and merges them back into the candidate-major layout.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from toolbox.config import Config
from toolbox.control.factory import make_law
from toolbox.plant.model import SwayYawModel
from toolbox.plant.uncertainty import PlantUncertainty
from toolbox.sim.compiled import CompiledSimulator, PlantCase, ScenarioResult
from toolbox.tuning.settings import AGGREGATES
from toolbox.tuning.space import Array

#: Stream of the tuning members in ``default_rng([seed, stream, i])``.
TUNING_STREAM = 101
#: Stream of the held-out members (out-of-sample scores).
HELD_OUT_STREAM = 102


def draw_members(cfg: Config, controller: str, count: int, stream: int) -> tuple[PlantCase, ...]:
    """``count`` plants of the ``[uncertainty]`` box from stream ``stream`` of ``[robust] seed``.

    Parameters
    ----------
    cfg : Config
        Plant, controller, ``[uncertainty]`` and ``[robust] seed``.
    controller : str
        The law each member's controller is (its nominal model at the drawn speed).
    count : int
        Number of members M.
    stream : int
        :data:`TUNING_STREAM` or :data:`HELD_OUT_STREAM`.
    """
    keys = [[cfg.robust.seed, stream, i] for i in range(count)]
    return draw_cases(cfg, cfg.uncertainty, controller, keys)


def draw_cases(
    cfg: Config, box: PlantUncertainty, controller: str, keys: Sequence[Sequence[int]]
) -> tuple[PlantCase, ...]:
    """One plant of ``box`` per seed key (``np.random.default_rng(key)``), as ensemble cases.

    Each case's controller is the law ``controller`` on the nominal model at the
    drawn speed (the speed is measured, the coefficients are not).
    """
    nominal = SwayYawModel.from_settings(cfg.plant)
    out = []
    for key in keys:
        d = box.draw(nominal.coefficients, np.random.default_rng(list(key)))
        model = SwayYawModel.from_settings(replace(cfg.plant, speed=d.speed), nominal.coefficients)
        law = make_law(cfg.controller, model, controller)
        out.append(PlantCase(replace(model, coefficients=d.coefficients), law, d.disturbance_scale))
    return tuple(out)


def nominal_case(cfg: Config, controller: str) -> PlantCase:
    """The nominal plant as an ensemble case (law ``controller`` on its nominal model)."""
    model = SwayYawModel.from_settings(cfg.plant)
    return PlantCase(model, make_law(cfg.controller, model, controller))


def cvar(costs: Array, alpha: float) -> Array:
    """Conditional value at risk: mean of the ``ceil(alpha M)`` largest of M costs (last axis).

    ``alpha = 1`` is the mean, ``alpha <= 1 / M`` the largest (worst case).
    """
    m = costs.shape[-1]
    k = max(1, math.ceil(alpha * m - 1e-12))
    return np.sort(costs, axis=-1)[..., m - k :].mean(axis=-1)


def aggregate(costs: Array, rule: str, alpha: float) -> Array:
    """Costs (..., M) over M members -> (...): ``mean``, ``worst`` (max) or ``cvar``.

    ``mean = sum_m J_m / M``, ``worst = max_m J_m`` and
    ``cvar = sum_{j > M - k} J_(j) / k`` with ``k = ceil(alpha M)`` and
    ``J_(1) <= ... <= J_(M)`` the sorted member costs.
    """
    if rule == "mean":
        return costs.mean(axis=-1)
    if rule == "worst":
        return costs.max(axis=-1)
    if rule == "cvar":
        return cvar(costs, alpha)
    raise ValueError(f"aggregate '{rule}' is unknown (allowed: {', '.join(AGGREGATES)})")


@dataclass(frozen=True)
class Ensemble:
    """M member plants (cases: plant x noise realisation) and the rule that aggregates
    a candidate's costs over them.

    Attributes
    ----------
    cases : tuple of PlantCase
        The members, length M.
    rule : str
        ``mean``, ``worst`` or ``cvar``.
    alpha : float
        CVaR tail share.
    plants : tuple of int
        The plant of every case (empty: case ``i`` is plant ``i``).
    noise : tuple of int
        The noise realisation of every case (empty: all on realisation 0, the
        closed loop's own noise).
    noise_seeds : tuple of int
        The seed of every realisation (for labels).
    """

    cases: tuple[PlantCase, ...]
    rule: str = "mean"
    alpha: float = 0.25
    plants: tuple[int, ...] = ()
    noise: tuple[int, ...] = ()
    noise_seeds: tuple[int, ...] = ()

    @property
    def size(self) -> int:
        """Number of cases (members M, or plant x noise cases)."""
        return len(self.cases)

    @property
    def plant_ids(self) -> tuple[int, ...]:
        """The plant of every case (default: case ``i`` is plant ``i``)."""
        return self.plants or tuple(range(self.size))

    def case_tags(self) -> list[str]:
        """``plant m`` per case, with ``noise seed s`` when the cases see several."""
        tags = [f"plant {p}" for p in self.plant_ids]
        if len(self.noise_groups()) == 1:
            return tags
        return [
            f"{t}, noise seed {self.noise_seeds[k]}" for t, k in zip(tags, self.noise, strict=True)
        ]

    def noise_groups(self) -> dict[int, list[int]]:
        """Case indices by noise realisation (0: the closed loop's own noise)."""
        groups: dict[int, list[int]] = {}
        for i, k in enumerate(self.noise or (0,) * self.size):
            groups.setdefault(k, []).append(i)
        return groups

    def tile(self, gains: Array) -> tuple[Array, list[PlantCase]]:
        """Gain rows (B, G) -> rows (B M, G) and one plant per row, candidate-major."""
        return np.repeat(gains, self.size, axis=0), list(self.cases) * len(gains)

    def run(
        self, evaluators: Sequence[Callable[..., list[ScenarioResult]]], gains: Array
    ) -> list[ScenarioResult]:
        """Every gain row (B, G) on every case, rows candidate-major (row ``b C + c``).

        ``evaluators[k]`` simulates on noise realisation ``k``. Compiled simulators
        run every row on its own realisation in one call; other evaluators run one
        call when every case is on realisation 0 (as without noise realisations),
        else one call per realisation, merged by :func:`merge_groups`.
        """
        sims = [e for e in evaluators if isinstance(e, CompiledSimulator)]
        if len(sims) == len(evaluators):
            rows, plants = self.tile(gains)
            noise = np.tile(np.asarray(self.noise or (0,) * self.size), len(gains))
            loops = [sim.closed_loop for sim in sims[1:]]
            return sims[0].run_rows(rows, plants=plants, noise=noise, loops=loops)
        groups = self.noise_groups()
        if len(groups) == 1 and 0 in groups:
            rows, plants = self.tile(gains)
            return evaluators[0](rows, plants=plants)
        parts = {}
        for k, idx in groups.items():
            cases = [self.cases[i] for i in idx]
            parts[k] = evaluators[k](np.repeat(gains, len(idx), axis=0), plants=cases * len(gains))
        return merge_groups(parts, groups, len(gains), self.size)

    def combine(self, costs: Array) -> Array:
        """Member costs (B, M) -> aggregated costs (B,)."""
        return aggregate(costs, self.rule, self.alpha)


def noise_cases(
    cases: Sequence[PlantCase], realisations: int, pairing: str
) -> tuple[tuple[PlantCase, ...], tuple[int, ...], tuple[int, ...]]:
    """Plants ``cases`` (M) on ``realisations`` (K) noise realisations: the cases,
    the plant and the noise realisation of each.

    ``all``: case ``k M + m`` is plant ``m`` on realisation ``k`` (M K cases);
    ``cycle``: case ``m`` is plant ``m`` on realisation ``m mod K`` (M cases).
    ``K = 1`` is the plants alone, on the closed loop's noise.
    """
    m = len(cases)
    if realisations == 1:
        return tuple(cases), tuple(range(m)), (0,) * m
    if pairing == "cycle":
        return tuple(cases), tuple(range(m)), tuple(i % realisations for i in range(m))
    plants = tuple(i for _ in range(realisations) for i in range(m))
    noise = tuple(k for k in range(realisations) for _ in range(m))
    return tuple(cases[i] for i in plants), plants, noise


def member_metrics(metrics: Sequence[dict[str, Array]], members: int) -> list[dict[str, Array]]:
    """Per-scenario metrics of B M rows -> one dict per scenario x member, each (B,).

    Scenario-major: entry ``s M + m`` is scenario ``s`` on member ``m``.
    """
    return [
        {k: v.reshape(-1, members)[:, m] for k, v in scen.items()}
        for scen in metrics
        for m in range(members)
    ]


def merge_groups(
    parts: Mapping[int, list[ScenarioResult]],
    groups: Mapping[int, list[int]],
    batch: int,
    size: int,
) -> list[ScenarioResult]:
    """Per-realisation results -> one result per scenario over B C rows, candidate-major.

    ``parts[k]`` holds the B C_k rows of the cases ``groups[k]`` (candidate-major
    within the group); row ``b C + groups[k][j]`` of the merged result is row
    ``b C_k + j`` of ``parts[k]``.
    """
    out = []
    for s, first in enumerate(next(iter(parts.values()))):
        metrics = {name: np.empty(batch * size) for name in first.metrics}
        diverged = np.empty(batch * size, dtype=bool)
        final = np.empty((batch * size, first.final_state.shape[1]))
        for k, idx in groups.items():
            res = parts[k][s]
            rows = (np.arange(batch)[:, None] * size + np.asarray(idx)[None, :]).ravel()
            for name, value in res.metrics.items():
                metrics[name][rows] = value
            diverged[rows] = res.diverged
            final[rows] = res.final_state
        out.append(ScenarioResult(metrics, diverged, final, first.backend))
    return out
