"""Every law on equal terms: super-twisting, first-order SMC and PID tuned alike.

Each law is tuned by one :func:`~toolbox.tuning.run.tune` call with the same
config (profile, requirements, ensemble), optimizer, budget, population and
seed, on its ``full`` space (every gain of the law: the ``paper`` space exists
for the super-twisting law only). One :class:`LawRow` per law summarises it.

Each row says what the law needs (:func:`~toolbox.control.needs.law_needs`: measured
signals, reference, nominal model, settings) and whether it is deployable with the
reasons, exactly as the law's tuning result says it (``deployable`` and
``deployable_reasons`` of :meth:`~toolbox.tuning.result.TuningResult.to_dict`, with
its ``certificate`` block when the result has one): compare-laws adds no verdict of its own.

Requirement margins are compared across requirements of different units as
*relative* margins, ``(limit - value) / limit`` over the active requirements
(finite limit); the binding requirement is the one with the smallest. Rudder
effort is measured on the nominal plant with the configured noise seed, as the
mean over the scenarios of the RMS rudder rate (deg/s) and of the rudder travel
(total variation, deg).

Example
-------
>>> from toolbox.profiles import load_profile
>>> from toolbox.tuning.compare_laws import compare_laws
>>> cmp = compare_laws(load_profile("engineering"), budget=400)  # doctest: +SKIP
>>> cmp.to_dict()["rows"][0]["controller"]                      # doctest: +SKIP
'sosmc'
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.config import Config
from toolbox.control.needs import law_needs
from toolbox.control.settings import CONTROLLERS
from toolbox.errors import ConfigError
from toolbox.tuning.result import TuningResult
from toolbox.tuning.run import check_tuning, resolve, tune

if TYPE_CHECKING:
    import pandas as pd

#: The laws compared, in table order: every registered law.
LAWS: tuple[str, ...] = CONTROLLERS
#: The search space every law is tuned on.
SPACE = "full"
#: The basis of a tuning result's ``deployable`` when it does not state one: its
#: requirements on the tuning plants (in sample), no certificate.
IN_SAMPLE_BASIS = "requirements on every tuning plant; no certificate"


@dataclass(frozen=True)
class Margins:
    """The smallest relative requirement margin of one requirements block.

    Attributes
    ----------
    min_margin : float
        ``min over active requirements of (limit - value) / limit`` (negative:
        violated; NaN when no requirement is active or applies).
    binding : str
        The requirement giving ``min_margin`` (``""`` when none).
    deployable : bool
        Every requirement met.
    reasons : tuple of str
        Plain sentences, one per requirement not met.
    """

    min_margin: float
    binding: str
    deployable: bool
    reasons: tuple[str, ...]


def margins(block: dict[str, Any]) -> Margins:
    """:class:`Margins` of a requirements block (``requirements``, ``deployable``,
    ``deployable_reasons``) as :func:`toolbox.requirements.summary` gives it."""
    rel = {
        r["name"]: float(r["margin"]) / float(r["limit"])
        for r in block["requirements"]
        if math.isfinite(float(r["limit"])) and not math.isnan(float(r["value"]))
    }
    binding = min(rel, key=rel.__getitem__) if rel else ""
    return Margins(
        min_margin=rel[binding] if rel else math.nan,
        binding=binding,
        deployable=bool(block["deployable"]),
        reasons=tuple(block["deployable_reasons"]),
    )


@dataclass(frozen=True)
class LawRow:
    """One tuned law of a :class:`LawComparison`.

    Attributes
    ----------
    controller : str
        ``sosmc``, ``fosmc`` or ``pid``.
    gains : dict of str to float
        The tuned gains by name.
    cost, rmse_deg : float
        In-sample J and mean RMSE over the scenarios, deg.
    default_cost : float
        In-sample J of the law's configured gains.
    oos_mean, oos_worst : float
        Out-of-sample J, mean and worst over the held-out cases (NaN when not scored).
    in_sample, out_of_sample : Margins
        Requirement margins in and out of sample (out: NaN and not deployable when
        not scored).
    rudder_rate_rms_deg_s, rudder_travel_deg : float
        Rudder effort on the nominal plant, mean over the scenarios.
    needs : dict
        What the law reads besides its gains (:func:`~toolbox.control.needs.law_needs`).
    deployable : bool
        The tuning result's own verdict (``TuningResult.to_dict()["deployable"]``).
    deployable_reasons : tuple of str
        Its reasons (empty when deployable).
    certificate : dict or None
        The tuning result's ``certificate`` block, when it has one.
    deployable_basis : str
        What the verdict rests on: the result's ``deployable_basis`` when it says,
        else :data:`IN_SAMPLE_BASIS`.
    """

    controller: str
    gains: dict[str, float]
    cost: float
    rmse_deg: float
    default_cost: float
    oos_mean: float
    oos_worst: float
    in_sample: Margins
    out_of_sample: Margins
    rudder_rate_rms_deg_s: float
    rudder_travel_deg: float
    needs: dict[str, Any]
    deployable: bool
    deployable_reasons: tuple[str, ...]
    certificate: dict[str, Any] | None = None
    deployable_basis: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-able row (the margins as nested dicts)."""
        return asdict(self)


NOT_SCORED = Margins(
    math.nan, "", False, ("not scored out of sample ([robust] oos_noise_seeds = 0)",)
)


def rudder_effort(res: TuningResult) -> tuple[float, float]:
    """Mean over the scenarios of the winner's RMS rudder rate (deg/s) and rudder
    travel (deg), re-simulated on the nominal plant with the tuning's noise."""
    from toolbox.sim.compiled import evaluate as simulate_batch

    runs = simulate_batch(res.loop, res.best_gains[None, :], res.backend, threads=1)
    rate = np.mean([run.metrics["rudder_rate_rms_deg_s"][0] for run in runs])
    travel = np.mean([run.metrics["rudder_tv_deg"][0] for run in runs])
    return float(rate), float(travel)


def law_row(res: TuningResult) -> LawRow:
    """The :class:`LawRow` of one tuning result (its verdict is the result's own)."""
    oos = res.out_of_sample
    rate, travel = rudder_effort(res)
    rep = res.to_dict()
    return LawRow(
        controller=res.controller,
        gains=res.best,
        cost=res.cost,
        rmse_deg=float(res.rmse_deg.mean()),
        default_cost=res.default_cost,
        oos_mean=math.nan if oos is None else float(oos["mean"]),
        oos_worst=math.nan if oos is None else float(oos["worst"]),
        in_sample=margins(res.requirements_summary()),
        out_of_sample=NOT_SCORED if oos is None else margins(oos),
        rudder_rate_rms_deg_s=rate,
        rudder_travel_deg=travel,
        needs=law_needs(res.loop.law),
        deployable=bool(rep["deployable"]),
        deployable_reasons=tuple(rep["deployable_reasons"]),
        certificate=rep.get("certificate"),
        deployable_basis=rep.get("deployable_basis", IN_SAMPLE_BASIS),
    )


@dataclass(frozen=True)
class LawComparison:
    """Outcome of :func:`compare_laws`.

    Attributes
    ----------
    optimizer, space : str
        The optimizer and the search space every law used.
    budget, population, seed : int
        The same for every law.
    requirements_mode : str
        ``enforce`` (the requirements constrain the tuning) or ``report``.
    rows : tuple of LawRow
        One per law, in the order asked.
    results : tuple of TuningResult
        The full tuning results, same order (not in :meth:`to_dict`).
    """

    optimizer: str
    space: str
    budget: int
    population: int
    seed: int
    requirements_mode: str
    rows: tuple[LawRow, ...]
    results: tuple[TuningResult, ...]

    def to_dict(self) -> dict[str, Any]:
        """What ``sosmc compare-laws --json`` prints: the shared settings and ``rows``."""
        return {
            "optimizer": self.optimizer,
            "space": self.space,
            "budget": self.budget,
            "population": self.population,
            "seed": self.seed,
            "requirements_mode": self.requirements_mode,
            "rows": [row.to_dict() for row in self.rows],
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per law: the scalar columns of :class:`LawRow`, margins flattened
        (``in_min_margin``, ``in_binding``, ``in_deployable``, ``out_...``)."""
        import pandas as pd

        records = []
        for row in self.rows:
            rec = {k: v for k, v in row.to_dict().items() if not isinstance(v, dict | list | tuple)}
            for tag, m in (("in", row.in_sample), ("out", row.out_of_sample)):
                rec |= {f"{tag}_min_margin": m.min_margin, f"{tag}_binding": m.binding}
                rec[f"{tag}_deployable"] = m.deployable
            records.append(rec)
        return pd.DataFrame(records)


def compare_laws(
    cfg: Config,
    laws: Sequence[str] = LAWS,
    optimizer: str | None = None,
    budget: int | None = None,
    population: int | None = None,
    seed: int | None = None,
    backend: str = "auto",
    threads: int | None = None,
) -> LawComparison:
    """Tune each law of ``laws`` on ``cfg`` with the same optimizer, budget, population and seed.

    Parameters
    ----------
    cfg : Config
        Profile or config: plant, scenarios, objective, requirements, ensemble.
    laws : sequence of str
        Laws to tune, a subset of :data:`LAWS` (no repeats).
    optimizer, budget, population, seed
        Overrides of ``[tuning]`` (``None``: the configured value), the same for every law.
    backend, threads
        Simulator of the tuning (see :func:`~toolbox.tuning.run.tune`).

    Raises
    ------
    ConfigError
        An unknown or repeated law, or an invalid ``[tuning]`` override.
    """
    bad = [law for law in laws if law not in LAWS]
    if bad or not laws or len(set(laws)) != len(laws):
        raise ConfigError(
            f"compare-laws: laws {list(laws)} must be distinct, from {', '.join(LAWS)}"
        )
    cfg = resolve(
        cfg, optimizer=optimizer, budget=budget, population=population, seed=seed, space=SPACE
    )
    # Every law is checked before the first one runs.
    objectives = [check_tuning(cfg, law, backend, threads) for law in laws]
    results = tuple(
        tune(cfg, law, backend=backend, threads=threads, objective=obj)
        for law, obj in zip(laws, objectives, strict=True)
    )
    t = cfg.tuning
    return LawComparison(
        optimizer=t.optimizer,
        space=t.space,
        budget=t.budget,
        population=t.population,
        seed=t.seed,
        requirements_mode=cfg.requirements.mode,
        rows=tuple(law_row(res) for res in results),
        results=results,
    )
