"""A design: the one heading controller a profile, a config or a recorded run fixes.

:class:`Design` holds the effective config (the gains written into
``[controller.<law>]``, ``[controller] kind`` set), where it came from, and
builds exactly the controller :func:`toolbox.simulate` runs for it::

    law       = make_law(cfg.controller, SwayYawModel.from_settings(cfg.plant), kind)
    actuator  = Actuator.from_plant(cfg.plant)         (position limit on the output;
                                                       servo T_delta and rate: the plant's)
    reference = ReferenceModel(prefilter, law.dt)       (if [simulation.prefilter] enabled)
    nominal_speed = cfg.plant.speed                     (the nominal model follows the speed)
    speed_parts   = speed_parts(cfg.controller, model)  (as the linearisation does)

A ``simulate`` run records its effective config (gains included); a ``tune`` run
records the config it started from and the winner's gains as its ``gain_<name>``
metrics, which are laid over it. The provenance (run id, config digest) travels
with the design into the exported C (:mod:`toolbox.export`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from numpy.typing import ArrayLike

from toolbox.config import Config, load_config
from toolbox.config_io import to_dict
from toolbox.control.arguments import describe, one_row
from toolbox.control.base import HeadingLaw
from toolbox.control.factory import make_law, speed_parts
from toolbox.control.settings import CONTROLLERS
from toolbox.errors import ConfigError, LogReadError
from toolbox.jsonio import config_hash
from toolbox.paths import as_path
from toolbox.plant.actuator import Actuator
from toolbox.plant.model import SwayYawModel
from toolbox.sim.controller import HeadingController
from toolbox.sim.reference_model import ReferenceModel
from toolbox.sim.run import with_gains

#: Run kinds that fix one design.
DESIGN_RUNS: tuple[str, ...] = ("simulation", "tuning", "validation")


@dataclass(frozen=True)
class Design:
    """One controller as designed.

    Attributes
    ----------
    config : Config
        The effective config: ``[controller] kind`` is the law, its table holds the gains.
    source : str
        Where it came from, e.g. ``profile engineering`` or ``run <id>``.
    run_id : str or None
        The recorded run it came from.
    digest : str
        Config digest: the run's recorded one, else that of :attr:`config` (what a
        ``simulate`` run of this design records).
    verdict : str
        What the run found of the design, in words: deployable or not and the
        certificate (a ``tune`` run's; ``""`` for other designs).
    """

    config: Config
    source: str
    run_id: str | None = None
    digest: str = ""
    verdict: str = ""

    def __post_init__(self) -> None:
        if not self.digest:
            object.__setattr__(self, "digest", config_hash(to_dict(self.config)))

    @property
    def kind(self) -> str:
        """The law's name."""
        return self.config.controller.kind

    @property
    def gains(self) -> dict[str, float]:
        """The gains by name."""
        return self.config.controller.gains(self.kind)

    @classmethod
    def from_config(
        cls,
        cfg: Config,
        gains: ArrayLike | Mapping[str, float] | None = None,
        controller: str | None = None,
        source: str = "config",
    ) -> Design:
        """The design of ``cfg`` with ``gains`` (default: the configured ones) for the law
        ``controller`` (default ``[controller] kind``).

        Raises
        ------
        ConfigError
            ``cfg`` not a :class:`Config`, an unknown law, or gains the law refuses.
        """
        if not isinstance(cfg, Config):
            raise ConfigError(f"from_config: cfg = {describe(cfg)} must be a toolbox.Config")
        kind = cfg.controller.kind if controller is None else controller
        if kind not in CONTROLLERS:
            raise ConfigError(
                f"from_config: controller = {describe(kind)} (allowed: {', '.join(CONTROLLERS)})"
            )
        cfg = replace(cfg, controller=replace(cfg.controller, kind=kind))
        if gains is not None:
            law = make_law(cfg.controller, SwayYawModel.from_settings(cfg.plant), kind)
            cfg = with_gains(cfg, kind, law.gain_names, one_row(law, gains, "from_config")[0])
        return cls(cfg, source)

    @classmethod
    def from_run(cls, run: str | os.PathLike[str], logs: str | os.PathLike[str] = "logs") -> Design:
        """The design of a recorded ``simulate`` or ``tune`` run (see the module docstring).

        Raises
        ------
        ConfigError
            No such run, a run of another kind, or a run that did not finish.
        """
        from toolbox.recording.recorder import CONFIG_NAME
        from toolbox.recording.run_folder import MCAP_NAME, resolve_run
        from toolbox.recording.runinfo import read_run_info

        logs_dir = as_path(logs, f"from_run {run}: logs")
        try:
            folder = resolve_run(logs_dir, str(run))
            info = read_run_info(folder / MCAP_NAME)
        except LogReadError as exc:
            raise ConfigError(f"from_run {run}: {exc}") from None
        where = f"run {info.run_id}"
        if info.kind not in DESIGN_RUNS:
            raise ConfigError(
                f"{where} is a {info.kind} run: a design comes from a tune or simulate run "
                "(or a validate run of one)"
            )
        if info.status != "complete":
            raise ConfigError(f"{where} is {info.status}: only a complete run fixes a design")
        if not (folder / CONFIG_NAME).is_file():
            raise ConfigError(f"{where} recorded no {CONFIG_NAME}")
        cfg = load_config(folder / CONFIG_NAME)
        verdict = ""
        if info.kind == "tuning":
            kind = info.labels.get("controller", cfg.controller.kind)
            cfg = _tuned(cfg, kind, info.metrics, where)
            verdict = _verdict(cfg, info.metrics)
        return cls(cfg, where, info.run_id, info.config_hash or "", verdict)

    def law(self) -> HeadingLaw:
        """The law as the simulator builds it (nominal model from the linearisation)."""
        cfg = self.config
        return make_law(cfg.controller, SwayYawModel.from_settings(cfg.plant), self.kind)

    def actuator(self) -> Actuator:
        """The fin of ``[plant]``: position limit on the output, servo side stated."""
        return Actuator.from_plant(self.config.plant)

    def reference_model(self, dt: float) -> ReferenceModel | None:
        """The configured prefilter at period ``dt`` (s), or ``None`` when it is off."""
        pre = self.config.simulation.prefilter
        return ReferenceModel.from_prefilter(pre, dt) if pre.enabled else None

    def controller(self) -> HeadingController:
        """Exactly the controller ``simulate`` runs for this design (module docstring);
        at another measured speed its nominal model is the linearisation at that speed,
        as in the tuning's plant ensemble (:func:`~toolbox.control.factory.speed_parts`)."""
        cfg = self.config
        model = SwayYawModel.from_settings(cfg.plant)
        law = make_law(cfg.controller, model, self.kind)
        return HeadingController(
            law,
            self.gains,
            self.actuator(),
            nominal_speed=cfg.plant.speed,
            reference=self.reference_model(law.dt),
            speed_parts=speed_parts(cfg.controller, model),
        )


def _verdict(cfg: Config, metrics: dict[str, Any]) -> str:
    """A tune run's verdict in words, from its metrics (``""`` if it recorded none)."""
    if "deployable" not in metrics:
        return ""
    text = f"deployable: {'yes' if metrics['deployable'] else 'no'}"
    keys = ("certified", "certificate_plants", "certificate_violations", "violation_rate_upper")
    if all(k in metrics for k in keys):
        c = cfg.certificate
        text += (
            f"; certificate: {'certified' if metrics['certified'] else 'not certified'}, "
            f"{metrics['certificate_violations']} of {metrics['certificate_plants']} fresh "
            f"plants break a requirement (violation probability <= "
            f"{float(metrics['violation_rate_upper']):.3g} at confidence {c.confidence:g}; "
            f"epsilon = {c.epsilon:g})"
        )
    return text


def _tuned(cfg: Config, kind: str, metrics: dict[str, Any], where: str) -> Config:
    """``cfg`` with the tuned gains of law ``kind`` (the run's ``gain_<name>`` metrics)."""
    if kind not in CONTROLLERS:
        raise ConfigError(f"{where} tuned an unknown controller {kind!r}")
    cfg = replace(cfg, controller=replace(cfg.controller, kind=kind))
    law = make_law(cfg.controller, SwayYawModel.from_settings(cfg.plant), kind)
    missing = [n for n in law.gain_names if f"gain_{n}" not in metrics]
    if missing:
        raise ConfigError(f"{where} recorded no tuned gains (metric gain_{missing[0]} is missing)")
    row = one_row(law, [metrics[f"gain_{n}"] for n in law.gain_names], where)
    return with_gains(cfg, kind, law.gain_names, row[0])
