"""``sosmc simulate``: closed-loop step responses of one controller."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "simulate the closed loop on the paper's set points (or your scenarios)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc simulate``."""
    from toolbox.commands.options import add_config_argument, add_logs_argument, add_plant_arguments

    add_config_argument(parser)
    add_plant_arguments(parser)
    parser.add_argument("--controller", default=None, help="sosmc, fosmc or pid (default: config)")
    parser.add_argument(
        "--gains",
        default=None,
        help="comma-separated gains: sosmc lam,mu1,mu2,wt; fosmc lam,k,phi; pid kp,ki,kd",
    )
    parser.add_argument(
        "--scenario", default=None, help="scenario name or 'all' (default: the config's list)"
    )
    parser.add_argument("--seed", type=int, default=None, help="noise seed (default: config)")
    add_logs_argument(parser, "folder for run output")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def select_scenarios(
    available: dict[str, Any], configured: tuple[str, ...], choice: str | None
) -> tuple[str, ...]:
    """``None`` -> the configured list; ``all`` -> every available; else one known name."""
    from toolbox.errors import ConfigError

    if choice is None:
        return configured
    if choice == "all":
        return tuple(dict.fromkeys([*configured, *available]))
    if choice not in available:
        raise ConfigError(f"unknown scenario '{choice}' (allowed: all, {', '.join(available)})")
    return (choice,)


def simulate_report(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """Run the simulation; returns the report dict and the closed loop's trajectories."""
    from dataclasses import replace

    import numpy as np

    from toolbox.commands.common import config_from_args, parse_floats
    from toolbox.config import CONTROLLERS
    from toolbox.errors import ConfigError
    from toolbox.sim.setup import build_closed_loop

    cfg = config_from_args(args)
    if args.controller is not None and args.controller not in CONTROLLERS:
        raise ConfigError(
            f"unknown controller '{args.controller}' (allowed: {', '.join(CONTROLLERS)})"
        )
    if args.seed is not None:
        if args.seed < 0:
            raise ConfigError(f"--seed {args.seed}: must be >= 0")
        cfg = replace(cfg, simulation=replace(cfg.simulation, seed=args.seed))
    names = select_scenarios(cfg.simulation.available, cfg.simulation.scenarios, args.scenario)
    loop = build_closed_loop(cfg, args.controller, names)
    gains = loop.default_gains if args.gains is None else parse_floats(args.gains, "--gains")
    gains = loop.law.check_gains(gains)
    trajs = loop.simulate(gains)
    metrics = loop.metrics(trajs)
    scenarios = []
    for tr, m in zip(trajs, metrics, strict=True):
        row = {
            "name": tr.signals.name,
            "command_deg": tr.signals.command_deg,
            "diverged": bool(tr.diverged[0]),
        }
        row.update({k: float(v[0]) for k, v in m.items()})
        scenarios.append(row)
    report = {
        "controller": loop.law.name,
        "gains": dict(zip(loop.law.gain_names, gains[0].tolist(), strict=True)),
        "coefficients": loop.model.coefficients.name,
        "speed": loop.model.speed,
        "seed": cfg.simulation.seed,
        "scenarios": scenarios,
        "mean_rmse_deg": float(np.mean([s["rmse_deg"] for s in scenarios])),
    }
    return report, (cfg, loop, trajs)


def record(args: argparse.Namespace, report: dict[str, Any], cfg: Any, trajs: Any) -> None:
    """Write the run folder (MCAP, RRD, summary, plot) and add its paths to ``report``."""
    from toolbox.config_io import to_dict
    from toolbox.recording.recorder import RunRecorder
    from toolbox.sim.plots import plot_step_responses
    from toolbox.sim.record import record_trajectories

    labels = {"controller": report["controller"], "coefficients": report["coefficients"]}
    with RunRecorder.create(
        args.logs,
        "simulation",
        to_dict(cfg),
        config_path=args.config,
        seed=report["seed"],
        labels=labels,
    ) as rec:
        record_trajectories(rec, trajs)
        rec.set_metrics(
            {
                "mean_rmse_deg": report["mean_rmse_deg"],
                **{f"rmse_deg_{s['name']}": s["rmse_deg"] for s in report["scenarios"]},
            }
        )
        title = f"{report['controller']} ({gains_text(report)}) on {report['coefficients']}"
        plot = plot_step_responses(trajs, rec.run_dir / "step_response.png", title)
    report.update(
        run_dir=str(rec.run_dir), mcap=str(rec.mcap_path), rrd=str(rec.rrd_path), plot=str(plot)
    )


def gains_text(report: dict[str, Any]) -> str:
    """``lam=0.5, mu1=...`` for titles and headers."""
    return ", ".join(f"{k}={v:g}" for k, v in report["gains"].items())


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
    from toolbox.commands.common import format_table, print_json

    report, (cfg, _loop, trajs) = simulate_report(args)
    record(args, report, cfg, trajs)
    if args.json:
        print_json(report)
        return 0
    print(
        f"{report['controller']} ({gains_text(report)}) on {report['coefficients']} at "
        f"{report['speed']} m/s, seed {report['seed']}"
    )
    rows = [[s["name"], s["command_deg"], *(s[c] for c in TABLE)] for s in report["scenarios"]]
    print(format_table(["scenario", "cmd deg", *TABLE.values()], rows))
    print(f"\nmean RMSE {report['mean_rmse_deg']:.4g} deg")
    print(f"run recorded in {report['run_dir']} (plot: {report['plot']})")
    print(f"replay it: sosmc replay {report['run_dir']}")
    return 0
