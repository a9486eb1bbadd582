"""The run configuration: one TOML file, composed of the settings each domain owns.

Sections and their owners: ``[plant]``, ``[disturbance]``
(:mod:`toolbox.plant.params`), ``[sensors]`` (:mod:`toolbox.sim.signals`),
``[controller]`` with ``[controller.sosmc]``, ``[controller.fosmc]``,
``[controller.pid]`` (:mod:`toolbox.control.settings`), ``[simulation]`` with
optional ``[[simulation.custom]]`` scenarios and ``[simulation.prefilter]``
(:mod:`toolbox.sim.settings`), ``[metrics]`` (:mod:`toolbox.sim.metrics`),
``[objective]``, ``[tuning]`` with ``[tuning.fosmc]``, ``[tuning.pid]``, and
``[robust]`` (:mod:`toolbox.tuning.settings`) and ``[campaign]``
(:mod:`toolbox.campaign.settings`) and ``[uncertainty]``, the set of plants a
design must work on (:mod:`toolbox.plant.uncertainty`), and ``[requirements]``, the
limits a deployable design meets (:mod:`toolbox.requirements.settings`), and
``[certificate]``, how a design is certified on fresh plants
(:mod:`toolbox.certificate.settings`). Every
key has a default; unknown keys are errors. The shipped default is
``experiments/configs/default.toml`` (the same values as these defaults), the
shipped profiles are in :mod:`toolbox.profiles`. :class:`Config` holds only the
checks that span sections.
"""

from __future__ import annotations

import os
import typing
from dataclasses import dataclass, field, fields
from typing import Any

from toolbox.campaign.settings import REPLACED_KEYS, CampaignSettings
from toolbox.certificate.settings import CertificateSettings
from toolbox.config_io import from_dict, read_toml, require, require_fields
from toolbox.control.base import check_gain_row
from toolbox.control.settings import LAWS, ControllerSettings
from toolbox.errors import ConfigError
from toolbox.plant.params import AMPLITUDE_MAX, DisturbanceSettings, PlantSettings
from toolbox.plant.uncertainty import PlantUncertainty
from toolbox.requirements.settings import RequirementSettings
from toolbox.sim.metrics import MetricSettings
from toolbox.sim.settings import SimulationSettings
from toolbox.sim.signals import SensorSettings
from toolbox.tuning.settings import ObjectiveSettings, RobustSettings, TuningSettings

__all__ = ["Config", "config_from_dict", "load_config", "require_config"]


@dataclass(frozen=True)
class Config:
    """A whole run configuration."""

    plant: PlantSettings = field(default_factory=PlantSettings)
    disturbance: DisturbanceSettings = field(default_factory=DisturbanceSettings)
    sensors: SensorSettings = field(default_factory=SensorSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    metrics: MetricSettings = field(default_factory=MetricSettings)
    objective: ObjectiveSettings = field(default_factory=ObjectiveSettings)
    tuning: TuningSettings = field(default_factory=TuningSettings)
    campaign: CampaignSettings = field(default_factory=CampaignSettings)
    uncertainty: PlantUncertainty = field(default_factory=PlantUncertainty)
    requirements: RequirementSettings = field(default_factory=RequirementSettings)
    robust: RobustSettings = field(default_factory=RobustSettings)
    certificate: CertificateSettings = field(default_factory=CertificateSettings)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, _SECTIONS[f.name]):
                raise ConfigError(
                    f"Config: {f.name} = {type(value).__name__} must be a "
                    f"{_SECTIONS[f.name].__name__} (load files with toolbox.load_config)"
                )
        require_fields(self)  # settings changed in Python with replace() skip the loader
        for kind, law in LAWS.items():  # every law's table, not only the one that runs
            check_gain_row(law, self.controller.gain_vector(kind), f"controller.{kind}")
        _check_scaled_disturbance(self)
        require(
            self.uncertainty.rudder_factor == "shared",
            "uncertainty.rudder_factor",
            self.uncertainty.rudder_factor,
            "shared (the interval certificate of the eq. 15 conditions bounds one rudder "
            'factor; "each" is for [campaign.uncertainty])',
        )
        hold = 1.0 / (self.controller.rate_hz * self.simulation.dt)
        if abs(hold - round(hold)) > 1e-9 or round(hold) < 1:
            raise ConfigError(
                f"controller.rate_hz = {self.controller.rate_hz!r}: the controller period must be "
                f"a whole multiple of simulation.dt = {self.simulation.dt!r}"
            )

    @property
    def hold(self) -> int:
        """Integration steps per controller sample."""
        return int(round(1.0 / (self.controller.rate_hz * self.simulation.dt)))


def _check_scaled_disturbance(cfg: Config) -> None:
    """The disturbance amplitude times the largest factor of each box that scales it
    stays within the amplitude's range (checked here, not when a draw is made)."""
    amplitude = cfg.disturbance.amplitude
    for key, box in (
        ("uncertainty", cfg.uncertainty),
        ("campaign.uncertainty", cfg.campaign.uncertainty),
    ):
        if amplitude * box.disturbance_scale[1] > AMPLITUDE_MAX:
            raise ConfigError(
                f"{key}.disturbance_scale = {list(box.disturbance_scale)!r} scales "
                f"disturbance.amplitude = {amplitude!r} beyond {AMPLITUDE_MAX:g} rad/s^2 "
                f"(allowed: factors <= {AMPLITUDE_MAX / amplitude:.4g})"
            )


#: The settings class of every section of :class:`Config`, by field name.
_SECTIONS: dict[str, type] = typing.get_type_hints(Config)


def require_config(cfg: Any, owner: str) -> Config:
    """``cfg`` if it is a :class:`Config` (``None``: the built-in defaults); a one-line
    :class:`ConfigError` naming ``owner`` otherwise (a dict, a file name, a profile name)."""
    if cfg is None:
        return Config()
    if isinstance(cfg, Config):
        return cfg
    text = repr(cfg) if len(repr(cfg)) <= 40 else f"a {type(cfg).__name__}"
    raise ConfigError(
        f"{owner}: cfg = {text} must be a toolbox.Config (toolbox.Config(), "
        "toolbox.load_config(path) or toolbox.load_profile(name) make one)"
    )


def load_config(path: str | os.PathLike[str] | None) -> Config:
    """Load a config file (``None``: the defaults); errors name the file and key."""
    if path is None:
        return Config()
    return config_from_dict(read_toml(path), str(path))


def config_from_dict(data: dict[str, Any], where: str = "config") -> Config:
    """Build a :class:`Config` from a nested mapping (as read from TOML)."""
    campaign = data.get("campaign") if isinstance(data, dict) else None
    for key, instead in REPLACED_KEYS.items():
        if isinstance(campaign, dict) and key in campaign:
            raise ConfigError(
                f"{where}: campaign.{key} is replaced by the [campaign.uncertainty] table "
                f"(the keys of [uncertainty]; write {instead} there)"
            )
    return from_dict(Config, data, where)
