"""``certify()``: a design on N fresh plants of the box, each on its own sensor noise.

::

    import toolbox
    cert = toolbox.certify(cfg, {"lam": 0.3, "mu1": 0.4, "mu2": 2.0, "wt": 0.2})
    cert.deployable, cert.violation_rate_upper     # nominal met and bound <= epsilon
    cert.to_dict()                                 # what `sosmc certify --json` prints
    cert.to_frame()                                # one row per plant

The plants and noise come from the certificate's own stream
(:mod:`toolbox.certificate.draw`); every scenario x plant runs through the
tuning's ensemble evaluator (:func:`toolbox.tuning.scores.on_cases`: each plant
a case on its own noise realisation), in chunks of
:data:`~toolbox.tuning.rescore.CHUNK` plants so that memory stays bounded; the
result does not depend on the chunking.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from toolbox.certificate.draw import draw_plants, noise_seeds
from toolbox.certificate.result import CertificateResult, plant_row
from toolbox.certificate.settings import CertificateSettings
from toolbox.config import Config, require_config
from toolbox.control.gains import gains_to_array, gains_to_dict
from toolbox.control.settings import LAWS
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.requirements import evaluate
from toolbox.requirements.need import p2p_needs
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.objective import TuningObjective
from toolbox.tuning.rescore import score_plants
from toolbox.tuning.scores import nominal_scores
from toolbox.tuning.space import Array


def resolve_settings(
    settings: CertificateSettings, seed: int | None = None, plants: int | None = None
) -> CertificateSettings:
    """``settings`` with the non-None overrides (``--seed``, ``--plants``), validated."""
    given = {k: v for k, v in (("seed", seed), ("plants", plants)) if v is not None}
    for key, value in given.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise ConfigError(f"certificate.{key} = {value!r}: expected an integer")
    overrides: dict[str, Any] = {k: int(v) for k, v in given.items()}
    return replace(settings, **overrides) if given else settings


def nominal_config(cfg: Config) -> Config:
    """``cfg`` without the ``[robust]`` tuning ensemble (the nominal plant on its noise)."""
    return replace(cfg, robust=replace(cfg.robust, members=0, noise_seeds=1))


def template_objective(
    cfg: Config, controller: str, backend: str = "auto", threads: int | None = None
) -> TuningObjective:
    """The nominal objective of law ``controller`` that certificate scorers derive from."""
    from toolbox.tuning.run import make_objective

    return make_objective(nominal_config(cfg), controller, "full", backend, threads)


def gain_row(objective: TuningObjective, gains: ArrayLike | Mapping[str, float] | None) -> Array:
    """The gains to certify as one checked row (1, G): named, in the law's order, or
    the configured gains (None)."""
    law = objective.loop.law
    if gains is None:
        values: ArrayLike = objective.loop.default_gains
    elif isinstance(gains, Mapping):
        values = gains_to_array(law, gains)
    else:
        values = gains
    g = law.check_gains(values)
    if g.shape[0] != 1:
        raise ConfigError(f"{law.name}: certify takes one set of gains, got {g.shape[0]}")
    return g


def certify(
    cfg: Config,
    gains: ArrayLike | Mapping[str, float] | None = None,
    controller: str | None = None,
    seed: int | None = None,
    plants: int | None = None,
    backend: str = "auto",
    threads: int | None = None,
    objective: TuningObjective | None = None,
) -> CertificateResult:
    """Certify one design on fresh plants of ``[uncertainty]``; arguments override
    ``[certificate]``.

    Parameters
    ----------
    cfg : Config
        Plant, scenarios, ``[uncertainty]``, ``[requirements]`` and ``[certificate]``.
    gains : array_like (G,) or mapping, optional
        The design, in the law's gain order or by name (default: the configured gains).
    controller : str, optional
        ``sosmc``, ``fosmc`` or ``pid`` (default: ``[controller] kind``).
    seed, plants : int, optional
        Overrides of ``[certificate] seed`` and ``plants``.
    backend, threads
        Simulator, as for :func:`toolbox.tuning.run.tune`.
    objective : TuningObjective, optional
        A tuning objective of the same config and law whose closed loop is the
        nominal plant (what :func:`~toolbox.tuning.run.tune` uses), reused.

    Raises
    ------
    ConfigError
        A bad setting, override or gain, before anything is simulated.
    """
    cfg = require_config(cfg, "certify")
    settings = resolve_settings(cfg.certificate, seed, plants)
    law = controller or cfg.controller.kind
    if law not in LAWS:
        raise ConfigError(f"certify: controller = {law!r:.40} (allowed: {', '.join(LAWS)})")
    if objective is not None and not isinstance(objective, TuningObjective):
        raise ConfigError(
            f"certify: objective = {objective!r:.40} must be a TuningObjective "
            "(toolbox.tuning.run.check_tuning makes one)"
        )
    template = objective or template_objective(cfg, law, backend, threads)
    g = gain_row(template, gains)
    name = template.loop.law.name
    cases = draw_plants(cfg, name, settings.size, settings.seed)
    seeds = noise_seeds(cfg, settings.size, settings.seed)
    return assess(template, cfg, g, cases, seeds, settings, backend, threads)


def assess(
    template: TuningObjective,
    cfg: Config,
    g: Array,
    cases: tuple[PlantCase, ...],
    seeds: list[int],
    settings: CertificateSettings,
    backend: str = "auto",
    threads: int | None = None,
) -> CertificateResult:
    """The certificate's statistics of design ``g`` (1, G) on plants ``cases``, plant
    ``i`` on the noise of ``seeds[i]``: :func:`certify` on its own stream, or the
    same count and bound on validation plants (``experiments/certificate_method.py``)."""
    start = time.perf_counter()
    req = cfg.requirements
    models = [SwayYawModel.from_settings(cfg.plant), *(c.model for c in cases)]
    scales = [1.0, *(c.disturbance_scale for c in cases)]
    need, *rest = p2p_needs(req, models, cfg.disturbance, scales)  # one run, nominal first
    nominal = nominal_scores(template, cfg, g, need)
    scores = score_plants(template, cfg, g, cases, seeds, backend, threads)
    needs = np.array(rest)
    need_rows = np.tile(needs, (len(scores.metrics), 1))
    per_plant = evaluate(req, scores.metrics, None, need_rows)
    per_case = [
        evaluate(req, [m], None, need_rows[s : s + 1]) for s, m in enumerate(scores.metrics)
    ]
    nominal_model = template.loop.model
    return CertificateResult(
        controller=template.loop.law.name,
        gains=gains_to_dict(template.loop.law, g[0]),
        settings=settings,
        scenarios=tuple(s.name for s in template.loop.signals),
        report=per_plant,
        case_counts=np.sum([~np.isnan(r.value) for r in per_case], axis=0).sum(axis=1),
        case_violations=np.sum([~r.met for r in per_case], axis=0).sum(axis=1),
        plants=tuple(
            plant_row(i, c, seeds[i], nominal_model, needs[i]) for i, c in enumerate(cases)
        ),
        costs=scores.costs,
        diverged=scores.diverged,
        nominal=nominal,
        steady_window=cfg.metrics.steady_window,
        backend=template.backend,
        elapsed_s=time.perf_counter() - start,
    )
