"""Monte Carlo robustness of the tuned controllers (the paper's claims, under uncertainty).

Every draw perturbs the plant the controllers were tuned on: a plant of the
``[campaign.uncertainty]`` box (:class:`~toolbox.plant.uncertainty.PlantUncertainty`,
the keys and draw of ``[uncertainty]``; by default every coefficient but ``m``
and ``Izz`` times its own factor uniform in 1 +- 0.3, the surge speed uniform in
1 to 2 m/s and the disturbance amplitude times a factor uniform in 0 to 2). The
controllers keep their nominal model (the unperturbed coefficients at the drawn
speed: the speed is measured, the coefficients are not). A draw is a pure
function of its fields.

Draws run on the compiled kernel when a C compiler is present (one kernel for
every draw: the plant is a run-time input), else on the numpy reference path;
the two agree to rounding. :func:`ensemble_plants` draws plants the same way,
one per candidate, for batches in which every candidate has its own plant.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from toolbox.config import Config, config_from_dict
from toolbox.control.gains import gains_to_dict
from toolbox.plant.model import SwayYawModel
from toolbox.plant.uncertainty import PlantDraw, PlantUncertainty
from toolbox.sim.compiled import PlantCase, evaluate
from toolbox.sim.setup import build_closed_loop
from toolbox.symbolic.conditions import gamma_range, levant_check, moreno_osorio_check, sup_a_dot
from toolbox.symbolic.envelope import Envelope
from toolbox.symbolic.model import derive_sliding
from toolbox.tuning.ensemble import draw_cases

#: Threads of the compiled path per draw (draws already run in parallel workers).
DRAW_THREADS = 1


@dataclass(frozen=True)
class RobustDraw:
    """One Monte Carlo draw applied to every tuned controller.

    Attributes
    ----------
    index : int
        Draw number; seeds ``np.random.default_rng([index, 1])``.
    uncertainty : PlantUncertainty
        The box of the draw (``[campaign.uncertainty]``).
    success_error_deg : float
        A controller succeeds when no scenario diverges and the largest |e| of the
        final ``[metrics] steady_window`` stays below this, deg.
    controllers : tuple of (str, tuple of float)
        Label and super-twisting gains of every controller, in the law's column order.
    config_hash : str
        Hash of the campaign config.
    """

    index: int
    uncertainty: PlantUncertainty
    success_error_deg: float
    controllers: tuple[tuple[str, tuple[float, ...]], ...]
    config_hash: str

    @property
    def task_id(self) -> str:
        """Deterministic id, e.g. ``robust-007-1a2b3c4d5e6f``."""
        from toolbox.campaign.tasks import stable_id

        return f"robust-{self.index:03d}-{stable_id('', asdict(self))[1:]}"

    @property
    def label(self) -> str:
        """Short human-readable name."""
        return f"robustness draw {self.index}"

    def run(self, cfg_dict: dict[str, Any]) -> dict[str, Any]:
        """The result of this draw on ``cfg_dict`` (see :func:`run_draw`)."""
        return run_draw(self, cfg_dict)


def draw_config(cfg: Config, draw: RobustDraw, plant: PlantDraw) -> Config:
    """The config of a draw: the drawn speed, scaled disturbance, its own noise seed."""
    return replace(
        cfg,
        plant=replace(cfg.plant, speed=plant.speed),
        disturbance=replace(
            cfg.disturbance, amplitude=cfg.disturbance.amplitude * plant.disturbance_scale
        ),
        simulation=replace(cfg.simulation, seed=cfg.simulation.seed + 1 + draw.index),
    )


def ensemble_plants(cfg: Config, batch: int, seed: int = 0) -> list[PlantCase]:
    """``batch`` plants of the ``[campaign.uncertainty]`` box, one per candidate.

    Member ``i`` draws from ``np.random.default_rng([seed, i, 2])``
    (:func:`~toolbox.tuning.ensemble.draw_cases`; the disturbance factor here
    on the whole scenario disturbance, see :class:`PlantCase`). Each member's
    controller is the configured super-twisting law on the nominal model at the
    drawn speed.
    """
    keys = [[seed, i, 2] for i in range(batch)]
    return list(draw_cases(cfg, cfg.campaign.uncertainty, "sosmc", keys))


def eq15(
    model: Any,
    law: Any,
    use_beta: bool,
    gains: np.ndarray,
    env: Envelope,
    phi_by_lam: dict[float, float] | None = None,
) -> dict:
    """Levant and Moreno-Osorio checks of super-twisting ``gains`` on the true plant of a draw.

    ``Phi`` depends on the gains through ``lam`` alone; ``phi_by_lam`` (one dict
    per plant) keeps the NLP's result per ``lam``, so controllers that share it
    (every paper-space winner) cost one search.
    """
    g = gains_to_dict(law, gains)
    mu1, mu2 = g["mu1"], g["mu2"]
    memo = {} if phi_by_lam is None else phi_by_lam
    if g["lam"] not in memo:
        der = derive_sliding(model, law.nominal, use_beta)
        memo[g["lam"]] = sup_a_dot(der, env, g["lam"]).Phi
    Phi = memo[g["lam"]]
    Gm, GM = gamma_range(model.paper_form.C3, g["wt"], env)
    return {
        "levant": levant_check(Phi, Gm, GM, mu1, mu2)["holds"],
        "moreno_osorio": moreno_osorio_check(Phi, Gm, GM, mu1, mu2)["holds"],
        "Phi": Phi,
    }


def run_draw(draw: RobustDraw, cfg_dict: dict[str, Any], backend: str = "auto") -> dict[str, Any]:
    """Simulate every controller on one draw; a JSON-able result.

    ``backend`` as for :func:`toolbox.sim.compiled.evaluate` (``auto``: compiled
    when a C compiler is present).

    Returns
    -------
    dict
        ``index``, ``speed`` (m/s), ``disturbance_amplitude`` (rad/s^2) and per
        controller label: ``rmse_deg`` (per scenario), ``mean_rmse_deg``,
        ``diverged``, ``success``, ``levant``, ``moreno_osorio`` and ``Phi``.
    """
    cfg = config_from_dict(cfg_dict)
    nominal = SwayYawModel.from_settings(cfg.plant).coefficients
    plant = draw.uncertainty.draw(nominal, np.random.default_rng([draw.index, 1]))
    dcfg = draw_config(cfg, draw, plant)
    loop = build_closed_loop(dcfg, "sosmc")
    true = replace(loop.model, coefficients=plant.coefficients)
    loop = replace(loop, model=true)
    gains = np.array([g for _, g in draw.controllers], dtype=float)
    res = evaluate(loop, gains, backend, threads=DRAW_THREADS)
    rmse = np.array([r.metrics["rmse_deg"] for r in res])
    steady = np.array([r.metrics["final_max_abs_error_deg"] for r in res])
    diverged = np.any([r.diverged for r in res], axis=0)
    env = Envelope()
    out: dict[str, Any] = {
        "index": draw.index,
        "speed": dcfg.plant.speed,
        "disturbance_amplitude": dcfg.disturbance.amplitude,
    }
    phi_by_lam: dict[float, float] = {}
    for k, (label, _g) in enumerate(draw.controllers):
        ok = bool(~diverged[k] & np.all(steady[:, k] < draw.success_error_deg))
        out[label] = {
            "rmse_deg": rmse[:, k].tolist(),
            "mean_rmse_deg": float(rmse[:, k].mean()),
            "diverged": bool(diverged[k]),
            "success": ok,
            **eq15(true, loop.law, dcfg.controller.use_beta, gains[k], env, phi_by_lam),
        }
    return out


def summarise_draws(draws: list[dict[str, Any]], labels: list[str]) -> list[dict[str, Any]]:
    """Per controller: success rate, RMSE spread and eq. 15 pass rates over the draws."""
    rows = []
    for label in labels:
        cells = [d[label] for d in draws]
        rmse = np.array([c["mean_rmse_deg"] for c in cells])
        diverged = np.array([c["diverged"] for c in cells], dtype=bool)
        finite = rmse[np.isfinite(rmse) & ~diverged]  # a diverged draw has no meaningful RMSE
        rows.append(
            {
                "controller": label,
                "draws": len(cells),
                "success_rate": float(np.mean([c["success"] for c in cells])),
                "rmse_mean": float(finite.mean()) if finite.size else float("nan"),
                "rmse_std": float(finite.std(ddof=1)) if finite.size > 1 else 0.0,
                "rmse_p95": float(np.percentile(finite, 95)) if finite.size else float("nan"),
                "levant_rate": float(np.mean([c["levant"] for c in cells])),
                "moreno_osorio_rate": float(np.mean([c["moreno_osorio"] for c in cells])),
            }
        )
    return rows
