"""Profiles: complete configs shipped with the package, to run as is or copy and edit.

``paper`` is the paper's problem (exactly the built-in defaults; the requirements
are only reported); ``engineering`` is the problem an engineer tunes for (a
rate-limited rudder, the requirements enforced). ``--profile NAME|FILE`` on the
commands selects one; ``--config FILE`` given with it is laid over it: the file's
keys replace the profile's, table by table (arrays, including
``[[simulation.custom]]`` scenarios, are replaced whole), every other key keeps
the profile's value. ``sosmc profile NAME`` prints a profile's file.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from toolbox.config import Config, config_from_dict, load_config
from toolbox.config_io import read_toml
from toolbox.errors import ConfigError

#: Names of the shipped profiles (files ``<name>.toml`` next to this module).
PROFILES: tuple[str, ...] = ("paper", "engineering")


def profile_path(profile: str) -> Path:
    """The file of a shipped profile's name, or ``profile`` itself as a TOML path."""
    if profile in PROFILES:
        return Path(__file__).with_name(f"{profile}.toml")
    if not isinstance(profile, (str, os.PathLike)):
        raise ConfigError(
            f"profile = {profile!r:.40}: expected {', '.join(PROFILES)} or a .toml file name"
        )
    path = Path(profile)
    if path.suffix != ".toml" and not path.exists():
        raise ConfigError(
            f"--profile {profile!r}: unknown profile (allowed: {', '.join(PROFILES)} "
            "or a .toml file)"
        )
    return path


def profile_text(profile: str) -> str:
    """The text of a profile's file (comments included), for a user to copy."""
    path = profile_path(profile)
    read_toml(path, "profile file")  # one-line errors: missing, not TOML
    return path.read_text(encoding="utf-8")


def load_profile(profile: str | None, config: str | os.PathLike[str] | None = None) -> Config:
    """The config of ``profile`` with the file ``config`` laid over it (see the module).

    ``profile=None`` is :func:`~toolbox.config.load_config` of ``config`` alone.
    Errors name the file (and the profile under it).
    """
    if profile is None:
        return load_config(config)
    base = read_toml(profile_path(profile), "profile file")
    if config is None:
        return config_from_dict(base, f"profile {profile}")
    top = read_toml(config)
    return config_from_dict(layer(base, top), f"{config} (over profile {profile})")


def layer(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``top`` laid over it: tables merged key by key, other values replaced."""
    out = dict(base)
    for key, value in top.items():
        below = out.get(key)
        both = isinstance(value, Mapping) and isinstance(below, Mapping)
        out[key] = layer(below, value) if both else value  # type: ignore[arg-type]
    return out
