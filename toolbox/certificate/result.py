"""The outcome of a certificate as a library object (what ``sosmc certify`` reports)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.certificate.draw import CERTIFICATE_STREAM
from toolbox.certificate.settings import CertificateSettings
from toolbox.certificate.stats import allowed_violations, violation_rate_upper
from toolbox.plant.model import SwayYawModel
from toolbox.plant.uncertainty import HYDRO
from toolbox.requirements import RequirementReport, reasons
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.space import Array

if TYPE_CHECKING:
    import pandas as pd


def _factor(value: float, nominal: float) -> float:
    """``value / nominal`` (1 where the nominal coefficient is 0)."""
    return value / nominal if nominal else 1.0


def plant_row(
    index: int, case: PlantCase, noise_seed: int, nominal: SwayYawModel, need: float
) -> dict[str, Any]:
    """What describes certificate plant ``index``: its speed (m/s), rudder and
    disturbance factors, noise seed, the rudder peak-to-peak its disturbance needs
    (deg, 0 with ``p2p_basis = "total"``) and its hydrodynamic factors."""
    true, nom = case.model.coefficients, nominal.coefficients
    return {
        "plant": index,
        "noise_seed": noise_seed,
        "speed": case.model.speed,
        "rudder_scale": _factor(true.Yuu_delta, nom.Yuu_delta),
        "disturbance_scale": case.disturbance_scale,
        "p2p_need_deg": need,
        **{f"coef_{n}": _factor(getattr(true, n), getattr(nom, n)) for n in HYDRO},
    }


@dataclass(frozen=True)
class CertificateResult:
    """Outcome of :func:`~toolbox.certificate.run.certify`.

    Attributes
    ----------
    controller : str
        The law certified.
    gains : dict of str to float
        The design, by gain name.
    settings : CertificateSettings
        Epsilon, confidence, seed and the plants drawn (``settings.size``).
    scenarios : tuple of str
        The scenarios every plant ran.
    report : RequirementReport
        Per plant (batch axis = plants, N): each requirement's worst value over
        the scenarios, its scenario and whether it is met.
    case_counts, case_violations : ndarray of int, shape (R,)
        Per requirement: scenario x plant runs it applies to, and those breaking it.
    plants : tuple of dict
        Per plant: :func:`plant_row`.
    costs : ndarray, shape (N,)
        J per plant (the tuning objective; the penalty where diverged).
    diverged : ndarray of bool, shape (N,)
        Plants on which any scenario diverged.
    nominal : dict
        The design on the nominal plant (:func:`toolbox.tuning.scores.nominal_scores`).
    steady_window : float
        ``[metrics] steady_window``, s (for the wording of the reasons).
    backend : str
        ``compiled`` or ``numpy``.
    elapsed_s : float
        Wall time of the certificate's simulations, s.
    """

    controller: str
    gains: dict[str, float]
    settings: CertificateSettings
    scenarios: tuple[str, ...]
    report: RequirementReport
    case_counts: np.ndarray
    case_violations: np.ndarray
    plants: tuple[dict[str, Any], ...]
    costs: Array
    diverged: np.ndarray
    nominal: dict[str, Any]
    steady_window: float
    backend: str
    elapsed_s: float

    @property
    def size(self) -> int:
        """Plants drawn, N."""
        return len(self.plants)

    @property
    def violating(self) -> np.ndarray:
        """Per plant (N,): some scenario breaks some requirement."""
        return ~self.report.feasible

    @property
    def violations(self) -> int:
        """Plants that break a requirement, k."""
        return int(self.violating.sum())

    @property
    def violation_rate_upper(self) -> float:
        """Clopper-Pearson upper bound on the violation probability at ``confidence``."""
        return violation_rate_upper(self.violations, self.size, self.settings.confidence)

    @property
    def certified(self) -> bool:
        """The bound is at most ``epsilon``."""
        return self.violation_rate_upper <= self.settings.epsilon

    @property
    def deployable(self) -> bool:
        """Every requirement met on the nominal plant, and :attr:`certified`."""
        return bool(self.nominal["deployable"]) and self.certified

    def requirement_rows(self) -> list[dict[str, Any]]:
        """Per requirement: ``name, limit, met`` (no plant breaks it), ``cases``,
        ``case_violations``, ``violations`` (plants), ``violation_rate_upper``,
        ``worst`` (largest value over every case; NaN where it applies nowhere) and
        ``where`` (its plant, scenario and plant factors)."""
        rep, conf = self.report, self.settings.confidence
        rows = []
        for r, name in enumerate(rep.names):
            broken = int((~rep.met[r]).sum())
            p = self._worst_plant(r)
            row: dict[str, Any] = {
                "name": name,
                "limit": float(rep.limit[r]),
                "met": broken == 0,
                "cases": int(self.case_counts[r]),
                "case_violations": int(self.case_violations[r]),
                "violations": broken,
                "violation_rate_upper": violation_rate_upper(broken, self.size, conf),
                "worst": math.nan if p is None else float(rep.value[r, p]),
                "where": None if p is None else self._where(r, p),
            }
            if name == "final_rudder_p2p_deg":
                row["basis"] = rep.p2p_basis
            rows.append(row)
        return rows

    def _worst_plant(self, r: int) -> int | None:
        """The plant of the largest value of requirement ``r`` (None: applies nowhere)."""
        values = self.report.value[r]
        if np.isnan(values).all():
            return None
        return int(np.nanargmax(values))

    def _where(self, r: int, p: int) -> dict[str, Any]:
        """Plant ``p``'s description where requirement ``r`` is worst."""
        keys = ("plant", "noise_seed", "speed", "rudder_scale", "disturbance_scale")
        scenario = self.scenarios[int(self.report.worst[r, p])]
        return {"scenario": scenario, **{k: self.plants[p][k] for k in keys}}

    def box_reasons(self) -> list[str]:
        """Why the bound exceeds ``epsilon``: one sentence for the count, one per broken
        requirement with its worst case (empty when :attr:`certified`)."""
        if self.certified:
            return []
        s, n, k = self.settings, self.size, self.violations
        allowed = allowed_violations(n, s.epsilon, s.confidence)
        out = [
            f"certificate: {k} of {n} fresh plants break a requirement, violation "
            f"probability <= {self.violation_rate_upper:.3g} at {s.confidence:g} "
            f"confidence > epsilon = {s.epsilon:g} (at most {max(allowed, 0)} allowed)"
        ]
        return out + self._requirement_reasons()

    def _requirement_reasons(self) -> list[str]:
        """One :func:`~toolbox.requirements.reasons` sentence per requirement broken on
        some plant, at its worst case, with the count of plants breaking it."""
        rep, rows = self.report, self.requirement_rows()
        idx = [r for r, row in enumerate(rows) if row["violations"]]
        if not idx:
            return []
        worst = [self._worst_plant(r) for r in idx]
        pooled = RequirementReport(
            tuple(rep.names[r] for r in idx),
            rep.limit[idx],
            np.array([[rep.value[r, p]] for r, p in zip(idx, worst, strict=True)]),
            np.arange(len(idx))[:, None],
            rep.mode,
            rep.p2p_basis,
        )
        labels = [self._label(rows[r]["where"], rows[r]["violations"]) for r in idx]
        return reasons(pooled, 0, self.steady_window, labels)

    def _label(self, where: dict[str, Any], broken: int) -> str:
        """``setpoint1, plant 17 at 1.32 m/s, rudder x0.61, disturbance x1.98; 12 of 90 plants``."""
        return (
            f"{where['scenario']}, plant {where['plant']} at {where['speed']:.3g} m/s, "
            f"rudder x{where['rudder_scale']:.3g}, disturbance x{where['disturbance_scale']:.3g}; "
            f"{broken} of {self.size} plants"
        )

    def reasons(self) -> list[str]:
        """Why the design is not deployable: the nominal plant's unmet requirements
        (``nominal plant: ...``), then :meth:`box_reasons`."""
        nominal = [f"nominal plant: {r}" for r in self.nominal["deployable_reasons"]]
        return nominal + self.box_reasons()

    def to_dict(self) -> dict[str, Any]:
        """JSON-able report: what ``sosmc certify --json`` prints (without run paths).

        Keys: ``controller, gains, plants, cases, scenarios, violations,
        violation_rate_upper, epsilon, confidence, seed, deployable, certified,
        allowed_violations, minimum_plants, worst`` (requirement -> worst value over
        every case), ``requirements`` (:meth:`requirement_rows`), ``reasons``,
        ``cost`` (``mean`` and ``worst`` J over the plants), ``diverged`` (plants),
        ``nominal`` (the nominal plant's block), ``streams``, ``backend``, ``elapsed_s``.
        """
        s, rows = self.settings, self.requirement_rows()
        seeds = [p["noise_seed"] for p in self.plants]
        return {
            "controller": self.controller,
            "gains": dict(self.gains),
            "plants": self.size,
            "cases": self.size * len(self.scenarios),
            "scenarios": list(self.scenarios),
            "violations": self.violations,
            "violation_rate_upper": self.violation_rate_upper,
            "epsilon": s.epsilon,
            "confidence": s.confidence,
            "seed": s.seed,
            "deployable": self.deployable,
            "certified": self.certified,
            "allowed_violations": allowed_violations(self.size, s.epsilon, s.confidence),
            "minimum_plants": s.minimum,
            "worst": {row["name"]: row["worst"] for row in rows},
            "requirements": rows,
            "reasons": self.reasons(),
            "cost": {"mean": float(self.costs.mean()), "worst": float(self.costs.max())},
            "diverged": int(self.diverged.sum()),
            "nominal": dict(self.nominal),
            "streams": {
                "plants": f"default_rng([{s.seed}, {CERTIFICATE_STREAM}, i]), i < {self.size}",
                "noise_seeds": [min(seeds), max(seeds)],
            },
            "backend": self.backend,
            "elapsed_s": self.elapsed_s,
        }

    def summary(self) -> dict[str, Any]:
        """What ``tune`` reports of its certificate: :meth:`to_dict` without the
        design (``controller``, ``gains``), which the tuning result already gives."""
        out = self.to_dict()
        for key in ("controller", "gains"):
            out.pop(key)
        return out

    def to_frame(self) -> pd.DataFrame:
        """One row per plant: :func:`plant_row`, ``cost`` (J), ``diverged``,
        ``violates`` and each requirement's worst value over the scenarios."""
        import pandas as pd

        rep = self.report
        rows = []
        for p, plant in enumerate(self.plants):
            values = {name: float(rep.value[r, p]) for r, name in enumerate(rep.names)}
            rows.append(
                {
                    **plant,
                    "cost": float(self.costs[p]),
                    "diverged": bool(self.diverged[p]),
                    "violates": bool(self.violating[p]),
                    **values,
                }
            )
        return pd.DataFrame(rows).set_index("plant")
