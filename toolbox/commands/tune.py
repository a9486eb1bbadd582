"""``sosmc tune``: tune the gains of a law with one of the six optimizers.

The work is :func:`toolbox.tuning.run.tune`; this command records the run, adds
the eq. 15 check of the super-twisting gains and formats
:meth:`~toolbox.tuning.result.TuningResult.to_dict`.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

HELP = "tune a law's gains (SAR, GA, FF, GWO, ABC or GSO) on the set points"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc tune``."""
    from toolbox.commands.options import (
        CONTROLLER_NAMES,
        add_config_argument,
        add_discretisation_argument,
        add_from_run_argument,
        add_logs_argument,
        add_profile_argument,
        add_vehicle_argument,
    )

    add_profile_argument(parser)
    add_config_argument(parser)
    add_vehicle_argument(parser)
    add_from_run_argument(parser)
    parser.add_argument(
        "--controller",
        default=None,
        choices=CONTROLLER_NAMES,
        help="law to tune (default: the config's [controller] kind, sosmc)",
    )
    parser.add_argument("--optimizer", default=None, help="sar, ga, ff, gwo, abc or gso")
    parser.add_argument(
        "--space", default=None, help="paper (sosmc: wt alone) or full (every gain of the law)"
    )
    parser.add_argument("--budget", type=int, default=None, help="function evaluations")
    parser.add_argument("--population", type=int, default=None, help="population size")
    parser.add_argument("--seed", type=int, default=None, help="optimizer seed")
    parser.add_argument("--backend", default="auto", help="auto, compiled or numpy")
    parser.add_argument("--envelope", default=None, help="envelope TOML for the eq. 15 check")
    add_discretisation_argument(parser)
    add_logs_argument(parser, "folder for run output")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


class Progress:
    """A tqdm bar of FEs with the best cost so far (only on a terminal; tqdm is
    imported only then)."""

    def __init__(self, budget: int, enabled: bool) -> None:
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=budget, unit="FE", file=sys.stderr, dynamic_ncols=True)

    def __call__(self, info: Any) -> None:
        if self.bar is not None:
            self.bar.update(info.n_evaluations - self.bar.n)
            self.bar.set_postfix_str(f"best {info.best_cost:.4g}")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def tune_report(args: argparse.Namespace) -> dict[str, Any]:
    """Run, record and check one tuning run; the report dict."""
    from toolbox.commands.common import (
        check_logs,
        check_trace_memory,
        config_from_args,
        config_path,
    )
    from toolbox.config_io import to_dict
    from toolbox.recording.recorder import RunRecorder
    from toolbox.tuning.record import TuningLogger, record_winner
    from toolbox.tuning.run import check_tuning, resolve, tune

    # Every check happens here, before the run folder exists.
    check_logs(args.logs)
    overrides = {
        k: getattr(args, k) for k in ("optimizer", "space", "budget", "population", "seed")
    }
    cfg = resolve(config_from_args(args), **overrides)
    envelope = _envelope(cfg, args)
    t, controller = cfg.tuning, cfg.controller.kind
    check_trace_memory(cfg, t.population)
    objective = check_tuning(cfg, controller, args.backend)
    labels = {"optimizer": t.optimizer, "controller": controller, "space": t.space}
    with RunRecorder.create(
        args.logs, "tuning", to_dict(cfg), config_path=config_path(args), seed=t.seed, labels=labels
    ) as rec:
        logger = TuningLogger(rec, objective.loop.law, objective.space)
        progress = Progress(t.budget, enabled=not args.json and sys.stderr.isatty())

        def callback(info: Any) -> None:
            logger(info)
            progress(info)

        try:
            res = tune(
                cfg, controller, callback=callback, backend=args.backend, objective=objective
            )
        finally:
            progress.close()
        record_winner(rec, res)
        report = res.to_dict()
        if envelope is not None:
            report["conditions"] = _conditions(cfg, envelope, res)
    report.update(run_dir=str(rec.run_dir), mcap=str(rec.mcap_path), rrd=str(rec.rrd_path))
    return report


def _envelope(cfg: Any, args: argparse.Namespace) -> Any:
    """The eq. 15 envelope (super-twisting only; ``None`` for the baselines)."""
    from toolbox.symbolic.envelope import load_envelope

    return load_envelope(args.envelope) if cfg.controller.kind == "sosmc" else None


def _conditions(cfg: Any, envelope: Any, res: Any) -> dict[str, Any]:
    """The eq. 15 check of the tuned super-twisting gains."""
    from toolbox.symbolic.report import check_conditions

    return check_conditions(cfg, res.best_gains, envelope).to_dict()


def run(args: argparse.Namespace) -> int:
    """Tune and print the result as text or JSON."""
    from toolbox.commands.common import deployable_text, format_table, print_json

    rep = tune_report(args)
    if args.json:
        print_json(rep)
        return 0
    best = ", ".join(f"{k} = {v:.4g}" for k, v in rep["best"].items())
    print(
        f"{rep['optimizer']} on the {rep['space']} space, seed {rep['seed']}: "
        f"{rep['evaluations']} FEs in {rep['elapsed_s']:.1f} s ({rep['backend']} simulator)"
    )
    print(f"{rep['controller']} gains: {best}")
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
    print("\n" + deployable_text(rep))
    if "out_of_sample" in rep:
        print(_held_out_line(rep["out_of_sample"]))
    if "conditions" in rep:
        print(_conditions_line(rep["conditions"]))
    print(f"\nrun recorded in {rep['run_dir']}")
    return 0


def _held_out_line(oos: dict[str, Any]) -> str:
    """One line: the winner and the default gains re-scored on held-out noise and plants."""
    plants = f"{oos['members']} fresh plants" if oos["members"] else "the nominal plant"
    return (
        f"\nout of sample ({len(oos['noise_seeds'])} fresh noise seeds x {plants}): "
        f"J {oos['aggregate']} = {oos['cost']:.5g} deg (worst {oos['worst']:.5g}), "
        f"default gains {oos['default']['cost']:.5g} deg"
    )


def _conditions_line(cond: dict[str, Any]) -> str:
    """One paragraph: the eq. 15 check of the tuned super-twisting gains."""
    lev, mo = cond["levant"], cond["moreno_osorio"]
    return (
        f"\neq. 15 check, continuous-time (Phi <= {cond['Phi_upper']:.4g} certified, "
        f"Gamma in [{cond['Gamma_m']:.4g}, "
        f"{cond['Gamma_M']:.4g}]): Levant {'holds' if lev['holds'] else 'fails'} "
        f"(mu1 margin {lev['mu1_margin']:+.3g}), Moreno-Osorio "
        f"{'holds' if mo['holds'] else 'fails'} (Phi margin {mo['Phi_margin']:+.3g})"
    )
