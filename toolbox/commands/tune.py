"""``sosmc tune``: tune the super-twisting gains with one of the six optimizers."""

from __future__ import annotations

import argparse
import sys
from typing import Any

HELP = "tune the super-twisting gains (SAR, GA, FF, GWO, ABC or GSO) on the set points"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc tune``."""
    from toolbox.commands.options import add_config_argument, add_logs_argument

    add_config_argument(parser)
    parser.add_argument("--optimizer", default=None, help="sar, ga, ff, gwo, abc or gso")
    parser.add_argument("--space", default=None, help="paper (wt alone) or full (4 gains)")
    parser.add_argument("--budget", type=int, default=None, help="function evaluations")
    parser.add_argument("--population", type=int, default=None, help="population size")
    parser.add_argument("--seed", type=int, default=None, help="optimizer seed")
    parser.add_argument("--backend", default="auto", help="auto, compiled or numpy")
    parser.add_argument("--envelope", default=None, help="envelope TOML for the eq. 15 check")
    add_logs_argument(parser, "folder for run output")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


class Progress:
    """A tqdm bar of FEs with the best cost so far (only on a terminal)."""

    def __init__(self, budget: int, enabled: bool) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=budget, unit="FE", disable=not enabled, file=sys.stderr, dynamic_ncols=True
        )

    def __call__(self, info: Any) -> None:
        self.bar.update(info.n_evaluations - self.bar.n)
        self.bar.set_postfix_str(f"best {info.best_cost:.4g}")

    def close(self) -> None:
        self.bar.close()


def tune_report(args: argparse.Namespace) -> dict[str, Any]:
    """Run, record and check one tuning run; the report dict."""
    from toolbox.commands.common import config_from_args
    from toolbox.config_io import to_dict
    from toolbox.recording.recorder import RunRecorder
    from toolbox.symbolic.envelope import load_envelope
    from toolbox.symbolic.report import analyse
    from toolbox.tuning.record import TuningLogger, record_winner
    from toolbox.tuning.run import make_objective, resolve, tune

    cfg = resolve(
        config_from_args(args),
        optimizer=args.optimizer,
        space=args.space,
        budget=args.budget,
        population=args.population,
        seed=args.seed,
    )
    t = cfg.tuning
    envelope = load_envelope(args.envelope)
    space = make_objective(cfg, backend="numpy").space
    labels = {"optimizer": t.optimizer, "controller": "sosmc", "space": t.space}
    with RunRecorder.create(
        args.logs, "tuning", to_dict(cfg), config_path=args.config, seed=t.seed, labels=labels
    ) as rec:
        logger = TuningLogger(rec, space)
        progress = Progress(t.budget, enabled=not args.json and sys.stderr.isatty())

        def callback(info: Any) -> None:
            logger(info)
            progress(info)

        try:
            res = tune(cfg, callback=callback, backend=args.backend)
        finally:
            progress.close()
        report = {
            "optimizer": res.optimizer,
            "seed": res.seed,
            "space": res.space,
            "best": res.best,
            "cost": res.cost,
            "rmse_deg": res.rmse_deg.tolist(),
            "scenarios": list(res.scenarios),
            "mean_rmse_deg": float(res.rmse_deg.mean()),
            "evaluations": res.result.n_evaluations,
            "budget": t.budget,
            "population": t.population,
            "backend": res.backend,
            "elapsed_s": res.elapsed_s,
            "default_cost": res.default_cost,
        }
        record_winner(
            rec,
            res,
            {
                "cost": res.cost,
                "mean_rmse_deg": report["mean_rmse_deg"],
                **{f"best_{k}": v for k, v in res.best.items()},
            },
        )
        report["conditions"] = analyse(cfg, envelope, res.best_gains)
    report.update(run_dir=str(rec.run_dir), mcap=str(rec.mcap_path), rrd=str(rec.rrd_path))
    return report


def run(args: argparse.Namespace) -> int:
    """Tune and print the result as text or JSON."""
    from toolbox.commands.common import format_table, print_json

    rep = tune_report(args)
    if args.json:
        print_json(rep)
        return 0
    best = ", ".join(f"{k} = {v:.4g}" for k, v in rep["best"].items())
    print(
        f"{rep['optimizer']} on the {rep['space']} space, seed {rep['seed']}: "
        f"{rep['evaluations']} FEs in {rep['elapsed_s']:.1f} s ({rep['backend']} simulator)"
    )
    print(f"best gains: {best}")
    gain = 100.0 * (1.0 - rep["cost"] / rep["default_cost"])
    print(
        f"cost J = {rep['cost']:.5g} deg (default gains: {rep['default_cost']:.5g} deg, "
        f"{gain:.1f} % lower)\n"
    )
    print(
        format_table(
            ["scenario", "RMSE deg"], list(zip(rep["scenarios"], rep["rmse_deg"], strict=True))
        )
    )
    cond = rep["conditions"]
    lev, mo = cond["levant"], cond["moreno_osorio"]
    print(
        f"\neq. 15 check (Phi = {cond['Phi']:.4g}, Gamma in [{cond['Gamma_m']:.4g}, "
        f"{cond['Gamma_M']:.4g}]): Levant {'holds' if lev['holds'] else 'fails'} "
        f"(mu1 margin {lev['mu1_margin']:+.3g}), Moreno-Osorio "
        f"{'holds' if mo['holds'] else 'fails'} (Phi margin {mo['Phi_margin']:+.3g})"
    )
    print(f"\nrun recorded in {rep['run_dir']}")
    return 0
