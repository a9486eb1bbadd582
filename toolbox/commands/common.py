"""Helpers shared by the sub-commands: config loading, gain parsing, output."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.commands.checks import check_logs, check_real
from toolbox.commands.options import add_config_argument, add_logs_argument, add_plant_arguments
from toolbox.config import Config
from toolbox.errors import ConfigError, LogReadError
from toolbox.jsonio import print_json
from toolbox.plant.params import SPEED_MAX, SPEED_MIN
from toolbox.profiles import load_profile
from toolbox.sim.setup import check_trace_memory
from toolbox.tables import text_table as format_table

__all__ = [
    "add_config_argument",
    "add_logs_argument",
    "add_plant_arguments",
    "check_logs",
    "check_trace_memory",
    "config_from_args",
    "config_path",
    "deployable_text",
    "format_table",
    "parse_floats",
    "parse_gains",
    "print_json",
]


def config_from_args(args: argparse.Namespace) -> Config:
    """The config file (or defaults; over ``--profile`` if given, see
    :mod:`toolbox.profiles`) with the plant and controller overrides of the
    command line (``--speed``, ``--coefficients``, ``--discretisation``, ``--controller``).

    Every configured gain table is checked by :class:`~toolbox.config.Config` itself,
    so that each command (and the Python API) accepts and rejects the same configs.
    """
    profile = getattr(args, "profile", None)
    if profile is not None and getattr(args, "from_run", None) is not None:
        raise ConfigError("--profile and --from-run exclude each other (a run records its config)")
    path = config_path(args)
    cfg = load_profile(profile, path)
    if getattr(args, "from_run", None) is not None and path is not None:
        warn_unfinished_run(args.from_run, Path(path).parent)
    plant = cfg.plant
    if getattr(args, "speed", None) is not None:
        check_real(args.speed, "--speed", SPEED_MIN, SPEED_MAX)
        plant = replace(plant, speed=float(args.speed))
    if getattr(args, "coefficients", None) is not None:
        plant = replace(plant, coefficients=args.coefficients)
    ctl = cfg.controller
    if getattr(args, "discretisation", None) is not None:
        ctl = replace(ctl, sosmc=replace(ctl.sosmc, discretisation=args.discretisation))
    if getattr(args, "controller", None) is not None:
        ctl = replace(ctl, kind=args.controller)
    cfg = replace(cfg, plant=plant, controller=ctl)
    cfg = vehicle_from_args(cfg, args)
    check_trace_memory(cfg, 1)
    return cfg


def warn_unfinished_run(ref: str, folder: Path) -> None:
    """One line on stderr when the run ``ref`` (its ``folder``) did not complete.

    Its ``config.toml`` is written when the run starts, so it is whole even when the
    run was cut (a rerun of an interrupted tune is what ``--from-run`` is for), but the
    user should know; commands that take a *design* from a run (``export``,
    ``validate``) refuse such a run instead (:meth:`~toolbox.sim.design.Design.from_run`).
    """
    from toolbox.recording.run_folder import MCAP_NAME
    from toolbox.recording.runinfo import read_run_info

    try:
        info = read_run_info(folder / MCAP_NAME)
    except LogReadError as exc:
        status = f"unreadable ({exc})"
    else:
        if info.complete:
            return
        status = info.status
    print(
        f"warning: --from-run {ref}: the run is {status}; its recorded config.toml is used",
        file=sys.stderr,
    )


def vehicle_from_args(cfg: Config, args: argparse.Namespace) -> Config:
    """``cfg`` with ``--vehicle FILE`` applied (unchanged without the option).

    The vehicle's coefficients, servo and identified speed range replace the
    config's (:func:`toolbox.identification.vehicle.apply_vehicle`);
    ``--coefficients`` with ``--vehicle`` is an error. Unless ``--no-fit-scenarios``,
    the reference model's limits and the scenario durations are then fitted to the
    vehicle (:func:`toolbox.sim.vehicle_fit.fit_to_vehicle`; a one-line summary on
    stderr without ``--json``).
    """
    path = getattr(args, "vehicle", None)
    if path is None:
        return cfg
    if getattr(args, "coefficients", None) is not None:
        raise ConfigError("--vehicle and --coefficients exclude each other (a vehicle has both)")
    from toolbox.identification.vehicle import apply_vehicle

    cfg = apply_vehicle(cfg, path)
    if not getattr(args, "fit_scenarios", True):
        return cfg
    from toolbox.sim.vehicle_fit import fit_to_vehicle

    fit = fit_to_vehicle(cfg)
    if not getattr(args, "json", False):
        print(fit.summary(path), file=sys.stderr)
    return fit.config


def config_path(args: argparse.Namespace) -> str | None:
    """The config file of a command: ``--config``, or ``--from-run``'s ``config.toml``."""
    ref = getattr(args, "from_run", None)
    if ref is None:
        return getattr(args, "config", None)
    if getattr(args, "config", None) is not None:
        raise ConfigError("--config and --from-run exclude each other")
    from toolbox.commands.checks import check_run_refs
    from toolbox.recording.recorder import CONFIG_NAME
    from toolbox.recording.run_folder import resolve_run

    check_run_refs(args.logs, [ref])
    try:
        path = resolve_run(args.logs, ref) / CONFIG_NAME
    except LogReadError as exc:  # name the option: "logs folder not found" alone does not
        raise ConfigError(f"--from-run {ref}: {exc}") from None
    if not path.is_file():
        raise ConfigError(f"--from-run {ref}: the run recorded no {CONFIG_NAME}")
    return str(path)


def check_gains(kind: str, values: Any, where: str) -> np.ndarray:
    """Gains of law ``kind`` from the command line or a config
    (:func:`~toolbox.control.base.check_gain_row`)."""
    from toolbox.control.base import check_gain_row
    from toolbox.control.settings import LAWS

    return check_gain_row(LAWS[kind], values, where)


def parse_gains(text: str, kind: str) -> np.ndarray:
    """``--gains`` of law ``kind``: numbers checked by :func:`check_gains`."""
    return check_gains(kind, parse_floats(text, "--gains"), "--gains")


def parse_floats(text: str, option: str) -> np.ndarray:
    """``"0.5,1,2"`` (or ``"0.5, 1, 2"``, ``"0.5 1 2"``) -> array; a clear error naming
    the option otherwise, an empty item (``"0.5,,1"``, a trailing comma) included."""
    items = re.split(r"\s*,\s*|\s+", text.strip()) if text.strip() else []
    if "" in items:
        raise ConfigError(
            f"{option} {text!r}: empty item {items.index('') + 1} (expected comma-separated "
            "numbers, e.g. 0.5,1,2)"
        )
    try:
        values = np.array([float(s) for s in items])
    except ValueError:
        raise ConfigError(f"{option} {text!r}: expected comma-separated numbers") from None
    if values.size == 0:
        raise ConfigError(f"{option} {text!r}: expected at least one number")
    return values


def requirements_mode_text(mode: str) -> str:
    """``enforced`` or ``reported only`` for a ``[requirements] mode``."""
    return "enforced" if mode == "enforce" else "reported only"


def deployable_text(report: Mapping[str, Any]) -> str:
    """Plain text of a report's requirements block: deployable, or not and why."""
    mode = requirements_mode_text(report["requirements_mode"])
    if report["deployable"]:
        return f"deployable: every requirement is met (requirements {mode})"
    lines = [f"NOT deployable (requirements {mode}):"]
    lines += [f"  - {reason}" for reason in report["deployable_reasons"]]
    return "\n".join(lines)
