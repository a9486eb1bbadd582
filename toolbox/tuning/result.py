"""The outcome of a tuning run as a library object (what ``sosmc tune`` reports)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from toolbox.control.gains import gains_to_dict
from toolbox.optim.result import OptimizeResult
from toolbox.requirements import RequirementReport, summary
from toolbox.requirements.evaluate import evaluate_on_plant
from toolbox.sim.setup import ClosedLoop
from toolbox.tuning.space import Array

if TYPE_CHECKING:
    import pandas as pd

    from toolbox.certificate.result import CertificateResult


@dataclass(frozen=True)
class TuningResult:
    """Outcome of :func:`~toolbox.tuning.run.tune`.

    Attributes
    ----------
    controller : str
        The tuned law (``sosmc``, ``fosmc``, ``pid``).
    optimizer, space : str
        Names of the optimizer and the search space.
    seed : int
        Seed of the optimizer's generator.
    budget, population : int
        Function evaluations allowed and population size.
    best_gains : ndarray, shape (G,)
        Every gain of the best candidate, in the law's column order.
    cost : float
        Its objective value J.
    rmse_deg : ndarray, shape (S,)
        Its RMSE per scenario, deg.
    scenarios : tuple of str
        Scenario names, in the order of ``rmse_deg``.
    result : OptimizeResult
        The optimizer's full result (history, every evaluation).
    elapsed_s : float
        Wall time of the optimisation, s.
    loop : ClosedLoop
        The closed loop it was tuned on (to re-simulate the winner).
    backend : str
        ``compiled`` or ``numpy``: which simulator evaluated the candidates.
    default_cost : float
        J of the configured ``[controller.<law>]`` gains, for comparison.
    in_sample : dict, optional
        Scores on what tuning saw (see :func:`toolbox.tuning.scores.in_sample`).
    out_of_sample : dict, optional
        Scores on the validation set: fresh noise seeds and plants (see
        :func:`toolbox.tuning.scores.out_of_sample`); None when ``[robust]
        oos_noise_seeds = 0``.
    candidate_steps : int
        Closed-loop steps the optimisation simulated: evaluations x cases
        (plants x noise realisations) x steps of every scenario.
    nominal : dict, optional
        The winner on the nominal plant with the configured noise
        (:func:`toolbox.tuning.scores.nominal_scores`).
    certificate : CertificateResult, optional
        The winner certified on fresh plants (:func:`toolbox.certificate.run.certify`);
        None when not certified (``tune(..., certify=False)``).
    """

    controller: str
    optimizer: str
    space: str
    seed: int
    budget: int
    population: int
    best_gains: Array
    cost: float
    rmse_deg: Array
    scenarios: tuple[str, ...]
    result: OptimizeResult
    elapsed_s: float
    loop: ClosedLoop
    backend: str
    default_cost: float
    in_sample: dict[str, Any] | None = None
    out_of_sample: dict[str, Any] | None = None
    candidate_steps: int = 0
    nominal: dict[str, Any] | None = None
    certificate: CertificateResult | None = None

    @property
    def best(self) -> dict[str, float]:
        """Best gains by the law's gain names."""
        return gains_to_dict(self.loop.law, self.best_gains)

    @cached_property
    def requirements(self) -> RequirementReport:
        """The ``[requirements]`` of the winner, re-simulated on the tuning's scenarios
        (same noise, same simulator), worst over the scenarios (batch of one)."""
        from toolbox.sim.compiled import evaluate as simulate_batch

        runs = simulate_batch(self.loop, self.best_gains[None, :], self.backend, threads=1)
        cfg = self.loop.config
        metrics = [run.metrics for run in runs]
        return evaluate_on_plant(cfg.requirements, metrics, self.loop.model, cfg.disturbance)

    def requirements_summary(self) -> dict[str, Any]:
        """``requirements_mode``, ``requirements``, ``deployable`` and
        ``deployable_reasons`` of the winner (:func:`toolbox.requirements.summary`):
        the in-sample ones (every scenario x tuning plant) when scored, else those
        of :attr:`requirements`."""
        keys = ("requirements_mode", "requirements", "deployable", "deployable_reasons")
        if self.in_sample is not None and "requirements" in self.in_sample:
            return {k: self.in_sample[k] for k in keys}
        window = self.loop.config.metrics.steady_window
        return summary(self.requirements, 0, window, self.scenarios)

    @property
    def deployable(self) -> bool:
        """Every requirement met on the nominal plant, and the certificate's bound at most
        ``[certificate] epsilon`` (False when not certified)."""
        return bool(self.verdict()["deployable"])

    def verdict(self) -> dict[str, Any]:
        """``requirements_mode``, ``requirements`` (the nominal plant's), ``deployable``
        (nominal plant and certificate), ``deployable_reasons`` (the nominal plant's
        unmet requirements, then the certificate's) and ``deployable_basis``."""
        nominal = self.nominal if self.nominal is not None else self.requirements_summary()
        keys = ("requirements_mode", "requirements")
        out = {k: nominal[k] for k in keys}
        reasons = list(nominal["deployable_reasons"])
        cert = self.certificate
        if cert is None:
            reasons.append("not certified (tune(..., certify=False) or [certificate] after_tune)")
            basis = "nominal plant; no certificate"
        else:
            reasons += cert.box_reasons()
            s = cert.settings
            basis = (
                f"nominal plant and certificate ({cert.size} fresh plants, seed {s.seed}, "
                f"epsilon {s.epsilon:g} at confidence {s.confidence:g})"
            )
        deployable = bool(nominal["deployable"]) and cert is not None and cert.certified
        return {
            **out,
            "deployable": deployable,
            "deployable_reasons": reasons,
            "deployable_basis": basis,
        }

    def history(self) -> dict[str, list[float]]:
        """Convergence per batch: ``fes`` (FEs so far), ``best`` (best J so far), ``mean``;
        for a constrained run also ``violation`` (of the best so far; 0: feasible)."""
        h = self.result.history
        out = {"fes": h.n_evaluations.tolist(), "best": h.best.tolist(), "mean": h.mean.tolist()}
        if self.result.violations is not None:
            out["violation"] = h.best_violation.tolist()
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-able report: exactly what ``sosmc tune --json`` prints, without the eq. 15
        ``conditions`` and the run paths that the command adds.

        Keys: ``controller, optimizer, seed, space, best`` (gains by name), ``cost,
        rmse_deg, scenarios, mean_rmse_deg, evaluations, candidate_steps, budget,
        population, backend, elapsed_s, default_cost``, then the winner's
        ``requirements_mode, requirements`` (nominal plant), ``deployable,
        deployable_reasons, deployable_basis`` (:meth:`verdict`), then ``in_sample``
        (role ``tuning``), ``out_of_sample`` (role ``validation``) and ``certificate``
        when present.
        """
        extra = {
            k: v
            for k, v in (("in_sample", self.in_sample), ("out_of_sample", self.out_of_sample))
            if v is not None
        }
        if self.certificate is not None:
            extra["certificate"] = self.certificate.summary()
        return {
            "controller": self.controller,
            "optimizer": self.optimizer,
            "seed": self.seed,
            "space": self.space,
            "best": self.best,
            "cost": self.cost,
            "rmse_deg": self.rmse_deg.tolist(),
            "scenarios": list(self.scenarios),
            "mean_rmse_deg": float(self.rmse_deg.mean()),
            "evaluations": int(self.result.n_evaluations),
            "candidate_steps": self.candidate_steps,
            "budget": self.budget,
            "population": self.population,
            "backend": self.backend,
            "elapsed_s": self.elapsed_s,
            "default_cost": self.default_cost,
            **self.verdict(),
            **extra,
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per scenario: ``scenario``, ``rmse_deg`` and the run's labels
        (``controller, optimizer, space, seed, cost``) and best gains (``gain_<name>``).

        The convergence history is :meth:`history` (``pandas.DataFrame(res.history())``).
        """
        import pandas as pd

        labels = {
            "controller": self.controller,
            "optimizer": self.optimizer,
            "space": self.space,
            "seed": self.seed,
            "cost": self.cost,
            **{f"gain_{k}": v for k, v in self.best.items()},
        }
        rows = [
            {"scenario": name, "rmse_deg": float(r), **labels}
            for name, r in zip(self.scenarios, self.rmse_deg, strict=True)
        ]
        return pd.DataFrame(rows)
