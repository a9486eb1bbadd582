"""What :func:`toolbox.validate` validates: a design is a config and one set of gains.

``design`` may be

- ``None``: the gains configured in the profile or config (``[controller.<law>]``);
- gains: an array in the law's order or a mapping by name, with ``profile``;
- a result of :func:`toolbox.tune` or :func:`toolbox.simulate`: its config and gains;
- a run folder or run reference (``str`` / path; ``logs`` to look it up): the
  config the run recorded and, for a tuning run, its best gains (``gain_<name>``
  in ``summary.json``; other runs record their gains in the config).

A design that carries its own config (a result, a run) excludes ``profile``
and ``config``: a run records its whole problem.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.control.base import Array, check_gain_matrix
from toolbox.control.gains import gains_to_array
from toolbox.control.settings import LAWS
from toolbox.errors import ConfigError
from toolbox.profiles import load_profile
from toolbox.sim.run import effective_config, with_gains


@dataclass(frozen=True)
class Design:
    """A config (``[controller.<law>]`` holding the design's gains) and where it came from.

    ``gains`` in the law's order, shape (G,); ``source``: ``config``, ``gains``,
    ``tuning result``, ``simulation result`` or ``run <id>``.
    """

    config: Config
    gains: Array
    source: str

    @property
    def controller(self) -> str:
        """The law's name."""
        return self.config.controller.kind


def resolve_design(
    design: Any,
    profile: str | Config | None = None,
    config: str | os.PathLike[str] | None = None,
    controller: str | None = None,
    scenarios: str | None = None,
    seed: int | None = None,
    logs: str | os.PathLike[str] = "logs",
) -> Design:
    """The :class:`Design` of ``design`` (module docstring) with the controller,
    scenario choice and noise seed written into its config.

    Raises
    ------
    ConfigError
        A config-carrying design with ``profile`` or ``config``, a controller other
        than the design's, gains of the wrong count or sign, an unknown run.
    """
    carried = _carried(design, logs)
    if carried is not None:
        if profile is not None or config is not None:
            raise ConfigError(
                f"validate: the design ({carried[2]}) carries its own config; drop profile/config"
            )
        cfg, gains, source = carried
        if controller is not None and controller != cfg.controller.kind:
            raise ConfigError(
                f"validate: controller {controller!r}, but the design ({source}) is a "
                f"{cfg.controller.kind} design"
            )
    else:
        cfg = profile if isinstance(profile, Config) else load_profile(profile, config)
        if isinstance(profile, Config) and config is not None:
            raise ConfigError("validate: give profile as a Config or a config file, not both")
        gains, source = design, "config" if design is None else "gains"
    cfg = effective_config(cfg, controller, scenarios, seed)
    kind = cfg.controller.kind
    law = LAWS[kind]
    values = cfg.controller.gain_vector(kind) if gains is None else gains
    if isinstance(values, Mapping):
        values = gains_to_array(law, values)
    g = check_gain_matrix(values, law.gain_specs, kind)
    if g.shape[0] != 1:
        raise ConfigError(f"validate: one set of {kind} gains, got {g.shape[0]}")
    names = tuple(s.name for s in law.gain_specs)
    return Design(with_gains(cfg, kind, names, g[0]), g[0], source)


def _carried(design: Any, logs: str | os.PathLike[str]) -> tuple[Config, Any, str] | None:
    """``(config, gains, source)`` of a design that carries its config, else ``None``."""
    if isinstance(design, (str, os.PathLike)):
        return _from_run(str(design), Path(logs))
    loop = getattr(design, "loop", None)
    if loop is not None and hasattr(design, "best_gains"):
        return loop.config, np.asarray(design.best_gains), "tuning result"
    if loop is not None and isinstance(getattr(design, "gains", None), Mapping):
        return loop.config, dict(design.gains), "simulation result"
    return None


def _from_run(ref: str, logs: Path) -> tuple[Config, Any, str]:
    """The recorded config and gains of run ``ref`` (module docstring)."""
    from toolbox.config import load_config
    from toolbox.recording.recorder import CONFIG_NAME
    from toolbox.recording.run_folder import SUMMARY_NAME, resolve_run

    run_dir = resolve_run(logs, ref)
    path = run_dir / CONFIG_NAME
    if not path.is_file():
        raise ConfigError(f"--from-run {ref}: the run recorded no {CONFIG_NAME}")
    cfg = load_config(path)
    try:
        summary = json.loads((run_dir / SUMMARY_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        summary = {}
    metrics = summary.get("metrics", {}) if isinstance(summary, dict) else {}
    if summary.get("kind") != "tuning":
        return cfg, None, f"run {run_dir.name}"
    kind = summary.get("labels", {}).get("controller", cfg.controller.kind)
    if kind not in LAWS:
        raise ConfigError(f"--from-run {ref}: unknown controller {kind!r} in its summary")
    names = [s.name for s in LAWS[kind].gain_specs]
    missing = [n for n in names if f"gain_{n}" not in metrics]
    if missing:
        raise ConfigError(f"--from-run {ref}: the tuning run recorded no gain_{missing[0]}")
    cfg = replace(cfg, controller=replace(cfg.controller, kind=kind))
    return cfg, {n: float(metrics[f"gain_{n}"]) for n in names}, f"run {run_dir.name}"
