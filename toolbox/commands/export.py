"""``sosmc export``: the designed controller as dependency-free C for the vehicle.

The design is a recorded run (``--from-run``, a ``tune`` or ``simulate`` run) or a
profile or config with gains (``--profile``, ``--config``, ``--vehicle``, ``--gains``,
``--controller`` and the plant and discretisation overrides of ``simulate``; with
``--vehicle`` the nominal model is the vehicle's, its prefilter fitted to it as
``simulate --vehicle`` fits it);
the work is :func:`toolbox.export.export_design`. Every check is made before the
first file is written.
"""

from __future__ import annotations

import argparse
from typing import Any

HELP = "export the designed controller as C99 for the vehicle (hc.h, hc.c, README.md)"

#: Options that a recorded run fixes (refused beside --from-run).
_DESIGN_OPTIONS = ("profile", "config", "gains", "controller", "discretisation", "speed",
                   "coefficients", "vehicle")  # fmt: skip


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc export``."""
    from pathlib import Path

    from toolbox.commands.options import (
        CONTROLLER_NAMES,
        add_config_argument,
        add_discretisation_argument,
        add_from_run_argument,
        add_logs_argument,
        add_plant_arguments,
        add_profile_argument,
        add_vehicle_argument,
    )

    parser.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder of the exported files: a new or empty folder (see --force)",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into a --out folder that is not empty, replacing the export's own files "
        "(<prefix>.h, <prefix>.c, README.md) of a previous export; other files are left alone",
    )
    parser.add_argument(
        "--prefix", default="hc", help="prefix of the files and C names (default: hc)"
    )
    add_from_run_argument(parser)
    add_logs_argument(parser, "folder of the recorded runs")
    add_profile_argument(parser)
    add_config_argument(parser)
    add_vehicle_argument(parser)
    add_plant_arguments(parser)
    parser.add_argument(
        "--controller", default=None, choices=CONTROLLER_NAMES, help="sosmc, fosmc or pid"
    )
    parser.add_argument(
        "--gains",
        default=None,
        help="comma-separated gains: sosmc lam,mu1,mu2,wt; fosmc lam,k,phi; pid kp,ki,kd",
    )
    add_discretisation_argument(parser)
    parser.add_argument(
        "--command-rate-max",
        type=float,
        default=None,
        metavar="DEG_S",
        help="a rate limit on the command itself, deg/s (default: none, as designed: the "
        "design's rudder rate limit is its servo's)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def design_from_args(args: argparse.Namespace) -> Any:
    """The :class:`~toolbox.sim.design.Design` the options name (every check, no files)."""
    from toolbox.commands.checks import check_run_refs
    from toolbox.commands.common import config_from_args, parse_gains
    from toolbox.errors import ConfigError
    from toolbox.sim.design import Design

    if args.from_run is not None:
        given = [
            f"--{n.replace('_', '-')}" for n in _DESIGN_OPTIONS if getattr(args, n) is not None
        ]
        if given:
            raise ConfigError(f"--from-run fixes the design: drop {', '.join(given)}")
        check_run_refs(args.logs, [args.from_run])
        return Design.from_run(args.from_run, args.logs)
    cfg = config_from_args(args)
    gains = None if args.gains is None else parse_gains(args.gains, cfg.controller.kind)
    return Design.from_config(cfg, gains, source=_source(args))


def _source(args: argparse.Namespace) -> str:
    """Where a design given by options comes from, in words (the options that shape it)."""
    base = f"profile {args.profile}" if args.profile else "the built-in defaults"
    over = [f"--config {args.config}"] if args.config else []
    over += [
        f"--{name} {getattr(args, name)}"
        for name in ("vehicle", "coefficients", "speed", "controller", "discretisation")
        if getattr(args, name) is not None
    ]
    return base + (f" with {' '.join(over)}" if over else "")


def run(args: argparse.Namespace) -> int:
    """Export and say what was written."""
    import math

    from toolbox.commands.checks import check_real
    from toolbox.export import check_out, check_prefix, export_design
    from toolbox.jsonio import print_json

    check_prefix(args.prefix)
    check_out(args.out, "--out", args.prefix, args.force, "give --force")
    rate = None
    if args.command_rate_max is not None:
        check_real(args.command_rate_max, "--command-rate-max", 0.0, 1e6, open_low=True)
        rate = math.radians(args.command_rate_max)
    design = design_from_args(args)
    result = export_design(design, args.out, args.prefix, rate, force=args.force)
    if args.json:
        print_json(result.to_dict())
        return 0
    ctrl = result.info.controller
    print(
        f"exported {design.kind} ({result.info.gains_text}) at {1.0 / ctrl.dt:g} Hz from "
        f"{design.source} (config digest {design.digest})"
    )
    if design.verdict:
        print(f"verdict of the run: {design.verdict}")
    for path in (result.header, result.source, result.readme):
        print(f"  {path}")
    print(f"build it: cc -std=c99 -O2 -Wall -Wextra -Wpedantic -c {result.source}")
    return 0
