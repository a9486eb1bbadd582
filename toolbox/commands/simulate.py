"""``sosmc simulate``: closed-loop step responses of one controller."""

from __future__ import annotations

import argparse

HELP = "simulate the closed loop on the paper's set points (or your scenarios)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc simulate``."""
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

    add_profile_argument(parser)
    add_config_argument(parser)
    add_vehicle_argument(parser)
    add_from_run_argument(parser)
    add_plant_arguments(parser)
    add_design_arguments(parser)
    add_discretisation_argument(parser)
    add_logs_argument(parser, "folder for run output")
    parser.add_argument(
        "--record",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="record a run folder (default: yes; --no-record for a quick look, no files)",
    )
    parser.add_argument(
        "--plot",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write the step-response PNG into the run folder (default: yes)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


TABLE = {
    "rmse_deg": "RMSE deg",
    "final_error_deg": "final e deg",
    "rise_time_s": "rise s",
    "settling_time_s": "settle s",
    "overshoot_pct": "overshoot %",
    "rudder_tv_deg": "rudder TV deg",
    "saturated_fraction": "sat frac",
    "hf_energy_fraction": "HF frac",
}


def run(args: argparse.Namespace) -> int:
    """Simulate, record the run, print a table or JSON."""
    from toolbox.commands.common import (
        check_logs,
        config_from_args,
        config_path,
        deployable_text,
        format_table,
        parse_gains,
        print_json,
    )
    from toolbox.sim.run import simulate

    if args.record:
        check_logs(args.logs)
    cfg = config_from_args(args)
    gains = None if args.gains is None else parse_gains(args.gains, cfg.controller.kind)
    res = simulate(cfg, None, gains, args.scenario, args.seed)
    report = res.to_dict()
    if args.record:
        report.update(res.record(args.logs, config_path(args), plot=args.plot))
    if args.json:
        print_json(report)
        return 0
    print(
        f"{report['controller']} ({res.gains_text()}) on {report['coefficients']} at "
        f"{report['speed']} m/s, seed {report['seed']}"
    )
    rows = [[s["name"], s["command_deg"], *(s[c] for c in TABLE)] for s in report["scenarios"]]
    print(format_table(["scenario", "cmd deg", *TABLE.values()], rows))
    print(f"\nmean RMSE {report['mean_rmse_deg']:.4g} deg")
    print(deployable_text(report).replace("deployable", "deployable on this plant", 1))
    print(f"  (deployability covers the {report['deployable_basis']})")
    if not args.record:
        print("not recorded (--no-record)")
        return 0
    plot = "" if report["plot"] is None else f" (plot: {report['plot']})"
    print(f"run recorded in {report['run_dir']}{plot}")
    print(f"replay it: sosmc replay {report['run_dir']}")
    return 0
