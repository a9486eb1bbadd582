"""``sosmc validate``: a design's scenarios on someone else's simulator."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "run a design's scenarios through any plant (MODULE:FACTORY) and check its requirements"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc validate``."""
    from toolbox.commands.options import (
        add_config_argument,
        add_design_arguments,
        add_discretisation_argument,
        add_from_run_argument,
        add_logs_argument,
        add_plant_arguments,
        add_profile_argument,
        add_vehicle_argument,
    )

    parser.add_argument(
        "--plant",
        required=True,
        metavar="MODULE:FACTORY",
        help="the plant: an importable module or a .py file, and a factory in it returning "
        "an object with reset(start), advance(dt, delta_c), output() (docs/validation.md)",
    )
    add_profile_argument(parser)
    add_config_argument(parser)
    add_from_run_argument(parser)
    add_plant_arguments(parser)
    add_vehicle_argument(parser)
    add_design_arguments(parser)
    add_discretisation_argument(parser)
    parser.add_argument(
        "--disturbance",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="apply the config's yaw disturbance through the plant's set_disturbance "
        "(default: yes)",
    )
    parser.add_argument(
        "--need",
        choices=("data", "model"),
        default="data",
        help="rudder holding need: from each run's rudder (data, default) or the design's model",
    )
    parser.add_argument(
        "--need-method",
        choices=("harmonic", "lowpass"),
        default="harmonic",
        help="how --need data estimates it (default: harmonic, at the disturbance's frequency)",
    )
    add_logs_argument(parser, "folder for run output (and --from-run lookups)")
    parser.add_argument(
        "--record",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write a run folder (default: yes)",
    )
    parser.add_argument(
        "--strict", action="store_true", help="exit 1 when a requirement is not met"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


#: Options that would change a design given by --from-run.
DESIGN_OPTIONS = (
    "profile", "config", "gains", "discretisation", "speed", "coefficients", "vehicle",
)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Check the inputs, validate, record the run, print a table or JSON."""
    from toolbox.commands.common import check_logs, config_from_args, parse_gains, print_json
    from toolbox.errors import ConfigError
    from toolbox.validation.loader import load_plant
    from toolbox.validation.run import validate

    check_logs(args.logs)
    if args.from_run is not None:
        clash = [name for name in DESIGN_OPTIONS if getattr(args, name) is not None]
        if clash:
            raise ConfigError(
                f"--from-run and --{clash[0]} exclude each other (the run is the design)"
            )
        design, profile = args.from_run, None
    else:
        profile = config_from_args(args)
        kind = profile.controller.kind
        design = None if args.gains is None else parse_gains(args.gains, kind)
    plant = load_plant(args.plant)
    res = validate(
        plant, design, profile, controller=args.controller, scenarios=args.scenario,
        seed=args.seed, disturbance=args.disturbance, need=args.need,
        need_method=args.need_method, logs=args.logs, name=args.plant,
    )  # fmt: skip
    report = res.to_dict()
    if args.record:
        report.update(res.record(args.logs, None))
    if args.json:
        print_json(report)
    else:
        print_report(report, res.gains_text())
    return 1 if args.strict and not report["deployable"] else 0


def print_report(report: dict[str, Any], gains: str) -> None:
    """The text report: header, metrics table (``sosmc simulate``'s columns and the
    samples the controller held), verdict."""
    from toolbox.commands.common import deployable_text, format_table
    from toolbox.commands.simulate import TABLE

    inputs = ", ".join(f"{k} {'yes' if v else 'no'}" for k, v in report["inputs"].items())
    print(
        f"{report['controller']} ({gains}) on plant {report['plant']} at {report['speed']} m/s, "
        f"seed {report['seed']}"
    )
    print(
        f"inputs: {inputs}; rudder measured on the {report['rudder_signal']}; holding need "
        f"from {report['holding_need']}"
    )
    held = {f["name"]: f["held"] for f in report["faults"]}
    rows = [
        [s["name"], s["command_deg"], *(s[c] for c in TABLE), held.get(s["name"], 0)]
        for s in report["scenarios"]
    ]
    print(format_table(["scenario", "cmd deg", *TABLE.values(), "held"], rows))
    print(f"\nmean RMSE {report['mean_rmse_deg']:.4g} deg")
    print(deployable_text(report))
    if "run_dir" in report:
        print(f"run recorded in {report['run_dir']}")
