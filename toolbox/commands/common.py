"""Helpers shared by the sub-commands: config loading, gain parsing, output."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from toolbox.commands.options import add_config_argument, add_logs_argument, add_plant_arguments
from toolbox.config import Config, load_config
from toolbox.errors import ConfigError
from toolbox.jsonio import print_json

__all__ = [
    "add_config_argument",
    "add_logs_argument",
    "add_plant_arguments",
    "config_from_args",
    "format_table",
    "parse_floats",
    "print_json",
]


def config_from_args(args: argparse.Namespace) -> Config:
    """The config file (or defaults) with the plant and controller overrides of the
    command line (``--speed``, ``--coefficients``, ``--discretisation``)."""
    cfg = load_config(getattr(args, "config", None))
    plant = cfg.plant
    if getattr(args, "speed", None) is not None:
        plant = replace(plant, speed=float(args.speed))
    if getattr(args, "coefficients", None) is not None:
        plant = replace(plant, coefficients=args.coefficients)
    ctl = cfg.controller
    if getattr(args, "discretisation", None) is not None:
        ctl = replace(ctl, sosmc=replace(ctl.sosmc, discretisation=args.discretisation))
    return replace(cfg, plant=plant, controller=ctl)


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
