"""``sosmc pareto``: the trade-off curve of tracking (J) against rudder effort.

The work is :func:`toolbox.tuning.pareto.pareto` (an epsilon-constraint sweep on
the worst RMS rudder rate); this command checks the options, writes the figure
and prints :meth:`~toolbox.tuning.pareto_result.ParetoResult.to_dict` or a table.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

HELP = "trade-off curve of the tuning cost J against rudder effort (epsilon-constraint sweep)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc pareto``."""
    from toolbox.commands.options import (
        CONTROLLER_NAMES,
        add_config_argument,
        add_logs_argument,
        add_profile_argument,
        add_vehicle_argument,
    )

    add_profile_argument(parser)
    add_config_argument(parser)
    add_vehicle_argument(parser)
    parser.add_argument(
        "--controller",
        default=None,
        choices=CONTROLLER_NAMES,
        help="law to tune (default: the config's [controller] kind, sosmc)",
    )
    parser.add_argument("--optimizer", default=None, help="sar, ga, ff, gwo, abc or gso")
    parser.add_argument("--points", type=int, default=6, help="effort limits (default: 6)")
    parser.add_argument(
        "--budget",
        type=int,
        default=None,
        help="FEs per run; the sweep spends points + 2 times this (default: config)",
    )
    parser.add_argument("--population", type=int, default=None, help="population size")
    parser.add_argument("--seed", type=int, default=None, help="seed every run's seed comes from")
    parser.add_argument(
        "--candidates",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="offer every evaluated design meeting the requirements to the front, not only "
        "the run winners (default: yes)",
    )
    parser.add_argument("--backend", default="auto", help="auto, compiled or numpy")
    add_logs_argument(parser, "folder of the figure when --png is not given")
    parser.add_argument(
        "--png",
        "--out",
        type=Path,
        default=None,
        metavar="FILE",
        help="figure of the curve (default: LOGS/pareto-CONTROLLER-OPTIMIZER-seedS.png)",
    )
    parser.add_argument(
        "--plot",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="write the figure (default: yes)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def pareto_report(args: argparse.Namespace) -> dict[str, Any]:
    """Check the options, run the sweep, write the figure; the report dict."""
    from toolbox.commands.checks import check_output_file
    from toolbox.commands.common import check_logs, check_trace_memory, config_from_args
    from toolbox.tuning.pareto import check_sweep, pareto
    from toolbox.tuning.run import resolve

    overrides = {k: getattr(args, k) for k in ("optimizer", "budget", "population", "seed")}
    cfg = resolve(config_from_args(args), **overrides)
    t, controller = cfg.tuning, cfg.controller.kind
    check_sweep(cfg, args.points)
    check_trace_memory(cfg, t.population)
    png = args.png
    if args.plot:
        if png is None:
            check_logs(args.logs)
            png = args.logs / f"pareto-{controller}-{t.optimizer}-seed{t.seed}.png"
        check_output_file(png, "--png", create_parents=True)
    res = pareto(
        cfg, controller, points=args.points, candidates=args.candidates, backend=args.backend
    )
    report = res.to_dict()
    report["png"] = str(res.plot(png)) if args.plot else None
    return report


def run(args: argparse.Namespace) -> int:
    """Sweep and print the result as text or JSON."""
    from toolbox.commands.common import format_table, print_json

    rep = pareto_report(args)
    if args.json:
        print_json(rep)
        return 0
    st = rep["settings"]
    print(
        f"{rep['controller']} tuned by {rep['optimizer']}: {st['runs']} runs of "
        f"{rep['budget']} FEs ({rep['evaluations']} in all) in {rep['elapsed_s']:.1f} s "
        f"({rep['backend']} simulator); "
        f"effort = worst RMS rudder rate, requirements {st['requirements_mode']}"
    )
    front = set(rep["non_dominated"])
    rows = [
        [
            i,
            p["kind"] if p["source"] == "winner" else f"{p['kind']} (candidate)",
            "-" if p["eps"] is None else p["eps"],
            p["cost"],
            p["effort"],
            "yes" if p["feasible"] else "no",
            "*" if i in front else "",
            ", ".join(f"{k} {v:.4g}" for k, v in p["gains"].items()),
        ]
        for i, p in enumerate(rep["points"])
    ]
    headers = ["#", "run", "eps deg/s", "J deg", "effort deg/s", "feasible", "front", "gains"]
    print(format_table(headers, rows))
    if rep["note"] is not None:
        print(f"\n{rep['note']}")
    if rep["png"] is not None:
        print(f"\nfigure: {rep['png']}")
    return 0
