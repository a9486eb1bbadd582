"""``sosmc identify``: fit the sway-yaw model family and the fin servo to trial logs."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

HELP = "identify a vehicle model (sway-yaw family + fin servo) from trial logs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc identify``."""
    parser.add_argument("trials", nargs="+", metavar="TRIAL", help="bag folder, .mcap, .csv or run")
    parser.add_argument(
        "--out", metavar="VEHICLE.toml", default=None, help="write the vehicle file"
    )
    parser.add_argument("--mapping", metavar="FILE", default=None, help="trial mapping TOML")
    parser.add_argument("--settings", metavar="FILE", default=None, help="identification TOML")
    parser.add_argument("--structure", default=None, help="fit this structure only (no selection)")
    parser.add_argument("--folds", type=int, default=None, help="cross-validation folds")
    parser.add_argument("--name", default="identified", help="name of the coefficient set")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def settings_from_args(args: argparse.Namespace) -> Any:
    """The identification settings of the command line (file, then options)."""
    from dataclasses import replace

    from toolbox.identification.settings import load_identification_settings

    s = load_identification_settings(args.settings)
    if args.structure is not None:
        s = replace(s, structures=(args.structure,))
    if args.folds is not None:
        s = replace(s, folds=args.folds)
    return s


def _check_out(out: str | None, name: str) -> None:
    """``--out`` a new file in a folder that can be written, ``--name`` a set name."""
    from toolbox.commands.checks import check_output_file
    from toolbox.plant.coefficients import check_set_name

    check_set_name(name, "--name")
    if out is not None:
        check_output_file(Path(out), "--out", new=True)


def run(args: argparse.Namespace) -> int:
    """Load, identify, write the vehicle file, print the report."""
    from toolbox.commands.common import format_table, print_json
    from toolbox.commands.native_stderr import plain_native_warnings
    from toolbox.identification.identify import identify
    from toolbox.recording.cli_output import warnings_to_stderr
    from toolbox.trials import load_trials

    settings = settings_from_args(args)
    _check_out(args.out, args.name)
    with plain_native_warnings(), warnings_to_stderr():  # a run read in part: one line
        trials = load_trials(args.trials, args.mapping)
    if args.folds is not None and args.folds > len(trials):
        from toolbox.errors import ConfigError

        raise ConfigError(
            f"--folds {args.folds}: more folds than trials ({len(trials)}); each fold "
            "holds at least one trial (1 = no selection)"
        )
    result = identify(trials, settings)
    report = result.to_dict()
    if args.out is not None:
        report["vehicle_file"] = str(result.vehicle(args.name).save(args.out))
    if args.json:
        print_json(report)
        return 0
    print(summary_text(report, format_table))
    return 0


def summary_text(report: dict[str, Any], table: Any) -> str:
    """The plain-text report of ``identify``."""
    lines = [f"structure: {report['structure']} ({report['why']})"]
    if report["candidates"]:
        rows = [(c["structure"], c["parameters"], c["held_out_cost"]) for c in report["candidates"]]
        lines += ["", table(["candidate", "parameters", "held-out cost"], rows)]
    est = report["estimates"]
    rows = [
        (n, p["value"], p["interval"][0], p["interval"][1], p["unit"])
        for n, p in est["parameters"].items()
    ]
    lines += ["", table(["parameter", "estimate", "95 % low", "95 % high", "unit"], rows)]
    servo = report["servo"]
    lines += [
        "",
        f"servo: T = {servo['time_constant_s']:.4g} s; rate limit "
        f"{servo['rate_max_deg_s']:.4g} deg/s ({servo['rate_limit']})",
    ]
    for w in est["warnings"]:
        lines.append(f"warning: {w}")
    rows = []
    for name, fits in report["fits"].items():
        rows.append(
            (name, *(fits.get(s, {}).get("fit_percent", math.nan) for s in ("r", "psi", "v")))
        )
    lines += ["", table(["trial", "r fit %", "psi fit %", "v fit %"], rows)]
    if "vehicle_file" in report:
        lines += ["", f"vehicle written to {report['vehicle_file']}"]
    return "\n".join(lines)
