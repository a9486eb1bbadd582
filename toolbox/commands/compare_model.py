"""``sosmc compare-model``: replay trials through a vehicle file; fit and RMS per signal."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

HELP = "replay trials through a vehicle model: fit % and RMS error per trial and signal, PNGs"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc compare-model``."""
    from toolbox.commands.options import add_logs_argument

    parser.add_argument("vehicle", metavar="VEHICLE.toml", help="vehicle file (sosmc identify)")
    parser.add_argument("trials", nargs="+", metavar="TRIAL", help="bag folder, .mcap, .csv or run")
    parser.add_argument("--mapping", metavar="FILE", default=None, help="trial mapping TOML")
    parser.add_argument(
        "--plots", metavar="DIR", type=Path, default=None,
        help="folder for the PNGs (default: <logs>/compare-model-<UTC time>)",
    )  # fmt: skip
    parser.add_argument("--no-plots", action="store_true", help="write no PNG")
    parser.add_argument(
        "--hold", choices=("mid", "start"), default="mid",
        help="inputs over a step: mean of its two samples (default) or the first",
    )  # fmt: skip
    add_logs_argument(parser, "folder under which the PNG folder goes")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _plot_folder(args: argparse.Namespace) -> Path:
    from datetime import UTC, datetime

    from toolbox.commands.checks import check_output_dir
    from toolbox.errors import ConfigError

    if args.plots is not None:
        folder = Path(args.plots)
    else:
        folder = args.logs / f"compare-model-{datetime.now(UTC):%Y%m%dT%H%M%SZ}"
    check_output_dir(folder, "--plots" if args.plots is not None else "--logs")
    if folder.exists() and any(folder.iterdir()):
        raise ConfigError(f"--plots {folder}: exists and is not empty")
    return folder


def run(args: argparse.Namespace) -> int:
    """Load the vehicle and trials, replay, write PNGs, print the fits."""
    from toolbox.commands.common import format_table, print_json
    from toolbox.commands.native_stderr import plain_native_warnings
    from toolbox.identification.compare import compare_model, draw_comparison, plot_path
    from toolbox.identification.vehicle import load_vehicle
    from toolbox.recording.cli_output import warnings_to_stderr
    from toolbox.sim.background import Forked
    from toolbox.trials import load_trials

    folder = None if args.no_plots else _plot_folder(args)
    vehicle = load_vehicle(args.vehicle)
    with plain_native_warnings(), warnings_to_stderr():  # a run read in part: one line
        trials = load_trials(args.trials, args.mapping)
    cmp = compare_model(vehicle, trials, args.hold)
    for line in cmp.warnings:  # a trial outside the identified speeds: compared, and said
        print(f"warning: {line}", file=sys.stderr)
    plots: dict[str, str] = {}
    if folder is not None:
        plots = {d.name: str(plot_path(folder, d.name)) for d in cmp.data}
        n = len(cmp.data)
        # half the figures in a forked child, half here: two cores draw at once
        child = Forked(
            lambda: draw_comparison(cmp, folder, range(0, n, 2)), "drawing the comparison PNGs"
        )
        try:
            draw_comparison(cmp, folder, range(1, n, 2))
            child.join()
        finally:
            child.reap()
    report: dict[str, Any] = cmp.to_dict() | {"plots": plots}
    if args.json:
        print_json(report)
        return 0
    rows = []
    for name, fits in report["fits"].items():
        cells = []
        for s in ("r", "psi", "v"):
            f = fits.get(s)
            cells += (
                [f["fit_percent"], f["rms"] * (180 / math.pi if s != "v" else 1.0)]
                if f
                else [math.nan] * 2
            )
        rows.append((name, *cells))
    headers = [
        "trial",
        "r fit %",
        "r rms deg/s",
        "psi fit %",
        "psi rms deg",
        "v fit %",
        "v rms m/s",
    ]
    print(format_table(headers, rows))
    if plots:
        print(f"\nplots in {folder}")
    return 0
