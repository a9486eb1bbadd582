"""Helpers shared by the sub-commands: config loading, gain parsing, output."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from toolbox.commands.checks import check_logs
from toolbox.commands.options import add_config_argument, add_logs_argument, add_plant_arguments
from toolbox.config import Config, load_config
from toolbox.errors import ConfigError
from toolbox.jsonio import print_json

__all__ = [
    "add_config_argument",
    "add_logs_argument",
    "add_plant_arguments",
    "check_logs",
    "config_from_args",
    "format_table",
    "parse_floats",
    "print_json",
]


def config_from_args(args: argparse.Namespace) -> Config:
    """The config file (or defaults) with the plant and controller overrides of the
    command line (``--speed``, ``--coefficients``, ``--discretisation``, ``--controller``).

    Every configured gain table is checked too, so that each command accepts and
    rejects the same configs (:func:`check_config_gains`).
    """
    cfg = load_config(getattr(args, "config", None))
    plant = cfg.plant
    if getattr(args, "speed", None) is not None:
        plant = replace(plant, speed=float(args.speed))
    if getattr(args, "coefficients", None) is not None:
        plant = replace(plant, coefficients=args.coefficients)
    ctl = cfg.controller
    if getattr(args, "discretisation", None) is not None:
        ctl = replace(ctl, sosmc=replace(ctl.sosmc, discretisation=args.discretisation))
    if getattr(args, "controller", None) is not None:
        ctl = replace(ctl, kind=args.controller)
    cfg = replace(cfg, plant=plant, controller=ctl)
    check_config_gains(cfg)
    return cfg


def check_config_gains(cfg: Config) -> None:
    """The one gain check of every command: each law's configured gains are finite
    and of the right sign (the rule of :func:`~toolbox.control.base.check_gain_matrix`)."""
    from toolbox.control.base import check_gain_matrix
    from toolbox.control.settings import LAWS

    for kind, law in LAWS.items():
        try:
            check_gain_matrix(cfg.controller.gain_vector(kind), law.gain_specs, kind)
        except ConfigError as exc:
            raise ConfigError(f"[controller.{kind}]: {exc}") from None


def parse_floats(text: str, option: str) -> np.ndarray:
    """``"0.5,1,2"`` -> array; a clear error naming the option otherwise."""
    items = [s for s in text.replace(" ", ",").split(",") if s]
    try:
        values = np.array([float(s) for s in items])
    except ValueError:
        raise ConfigError(f"{option} {text!r}: expected comma-separated numbers") from None
    if values.size == 0:
        raise ConfigError(f"{option} {text!r}: expected at least one number")
    return values


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain aligned text table; floats with 4 significant digits."""

    def cell(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            return "-" if not math.isfinite(v) else f"{v:.4g}"
        return str(v)

    text = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in text)) for i, h in enumerate(headers)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(headers, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in text]
    return "\n".join(lines)
