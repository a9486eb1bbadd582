"""What :func:`toolbox.validate` validates: a :class:`toolbox.sim.design.Design`.

``design`` may be

- ``None``: the gains configured in the profile or config (``[controller.<law>]``);
- gains: an array in the law's order or a mapping by name, with ``profile``;
- a result of :func:`toolbox.tune` or :func:`toolbox.simulate`: its config and gains;
- a :class:`~toolbox.sim.design.Design`;
- a run reference (``str`` / path; ``logs`` to look it up): a recorded ``tune``,
  ``simulate`` or ``validate`` run (:meth:`Design.from_run
  <toolbox.sim.design.Design.from_run>`).

A design that carries its own config (a result, a design, a run) excludes
``profile`` and ``config``: a run records its whole problem. The controller is
then exactly the one ``simulate`` runs for it (``Design.controller()``).
"""

from __future__ import annotations

import numbers
import os
from typing import Any

from toolbox.config import Config
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile
from toolbox.sim.design import Design
from toolbox.sim.run import effective_config


def resolve_design(
    design: Any,
    profile: str | Config | None = None,
    config: str | os.PathLike[str] | None = None,
    controller: str | None = None,
    scenarios: str | None = None,
    seed: int | None = None,
    logs: str | os.PathLike[str] = "logs",
) -> Design:
    """The :class:`~toolbox.sim.design.Design` of ``design`` (module docstring) with the
    scenario choice and noise seed written into its config.

    Raises
    ------
    ConfigError
        A config-carrying design with ``profile`` or ``config``, a controller other
        than the design's, gains of the wrong count or sign, an unknown run.
    """
    found = _carried(design, logs)
    if found is not None:
        if profile is not None or config is not None:
            raise ConfigError(
                f"validate: the design ({found.source}) carries its own config; drop profile/config"
            )
        if controller is not None and controller != found.kind:
            raise ConfigError(
                f"validate: controller {controller!r}, but the design ({found.source}) is a "
                f"{found.kind} design"
            )
    else:
        if isinstance(profile, Config) and config is not None:
            raise ConfigError("validate: give profile as a Config or a config file, not both")
        cfg = profile if isinstance(profile, Config) else load_profile(profile, config)
        if isinstance(design, (numbers.Number, bool)):
            raise ConfigError(
                f"validate: design = {design!r} must be gains (a list, array or mapping), a "
                "tuning or simulation result, a Design or a run reference (or None)"
            )
        source = "config" if design is None else "gains"
        found = Design.from_config(cfg, design, controller, source=source)
    cfg = effective_config(found.config, None, scenarios, seed)
    return Design(cfg, found.source, found.run_id)


def _carried(design: Any, logs: str | os.PathLike[str]) -> Design | None:
    """The design of an argument that carries its config, else ``None``."""
    if isinstance(design, Design):
        return design
    if isinstance(design, (str, os.PathLike)):
        return Design.from_run(design, logs)
    loop = getattr(design, "loop", None)
    if loop is not None and hasattr(design, "best_gains"):
        cfg = loop.config
        return Design.from_config(cfg, design.best_gains, loop.law.name, source="tuning result")
    if loop is not None and hasattr(design, "gains"):
        return Design.from_config(loop.config, design.gains, source="simulation result")
    return None
