"""``sosmc campaign``: the paper's optimizer comparison, robustness and chattering studies."""

from __future__ import annotations

import argparse
import sys
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

HELP = "compare the six optimizers over many seeds (Fig. 4), with statistics and a report"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc campaign``."""
    from toolbox.commands.options import (
        add_config_argument,
        add_logs_argument,
        add_profile_argument,
    )

    add_config_argument(parser)
    add_profile_argument(parser)
    add_logs_argument(parser, "folder for run output; campaigns go to <logs>/campaigns/<id>")
    add = parser.add_argument
    add("--optimizers", nargs="+", default=None, metavar="NAME", help="subset of the six")
    add("--seeds", type=int, default=None, help="runs per optimizer and space (default 30)")
    add(
        "--space",
        default=None,
        help="paper, full, reduced, both (paper and full, the default) or all",
    )
    add(
        "--budget",
        type=int,
        default=None,
        help="FEs per run; 0 (as [campaign] budget = 0) or none: the [tuning] budget",
    )
    add("--population", type=int, default=None,
        help="population of every run; 0 (as [campaign] population = 0) or none: the "
        "[tuning] population")  # fmt: skip
    add("--ladder", type=int, nargs="+", default=None, metavar="FES",
        help="also run every task at these budgets, e.g. 200 1000 2000")  # fmt: skip
    add("--draws", type=int, default=None, help="robustness Monte Carlo draws (default 40)")
    add("--workers", type=int, default=None, help="local worker processes (default 2)")
    add("--scheduler", default=None, metavar="ADDRESS", help="run on this Dask scheduler")
    add(
        "--quick",
        action="store_true",
        help="[campaign] quick sizes (paper: 3 seeds, budget 200, 4 draws; engineering: 2, "
        "160, 2); an explicit "
        "--seeds, --budget or --draws wins",
    )
    add("--out", type=Path, default=None, help="campaign folder (default <logs>/campaigns/<id>)")
    add("--report", type=Path, default=None, help="markdown report (default <out>/report.md)")
    add("--json", action="store_true", help="print one JSON object")


def settings_from_args(args: argparse.Namespace) -> Any:
    """The ``[campaign]`` settings with the command-line overrides (validated)."""
    from toolbox.campaign.settings import SPACE_CHOICES
    from toolbox.commands.common import config_from_args
    from toolbox.errors import ConfigError

    s = config_from_args(args).campaign
    given: dict[str, Any] = {}
    if args.space is not None:
        if args.space not in SPACE_CHOICES:
            raise ConfigError(f"--space {args.space!r} (allowed: {', '.join(SPACE_CHOICES)})")
        given["spaces"] = SPACE_CHOICES[args.space]
    if args.ladder is not None:
        given["budget_ladder"] = tuple(args.ladder)
    if args.optimizers is not None:
        given["optimizers"] = tuple(n for a in args.optimizers for n in a.split(",") if n)
    for key, attr in (("seeds", "seeds"), ("budget", "budget"), ("population", "population"),
                      ("robust_draws", "draws"), ("workers", "workers")):  # fmt: skip
        if getattr(args, attr) is not None:
            given[key] = getattr(args, attr)
    return replace(s, **given, **_explicit_quick(given)) if given else s


def _explicit_quick(given: dict[str, Any]) -> dict[str, Any]:
    """``quick_*`` sizes equal to the explicit ``--seeds``, ``--budget``, ``--draws``.

    An explicit size wins over ``--quick`` (a budget of 0, the ``[tuning]``
    budget, leaves the quick budget as it is).
    """
    pairs = (("seeds", "quick_seeds"), ("budget", "quick_budget"), ("robust_draws", "quick_draws"))
    out = {quick: given[key] for key, quick in pairs if key in given}
    if out.get("quick_budget") == 0:
        del out["quick_budget"]
    return out


def default_folder(cfg: Any, settings: Any, quick: bool, logs: Path = Path("logs")) -> Path:
    """``<logs>/campaigns/campaign-<hash>``: the same config and settings give the same folder."""
    from toolbox.campaign.tasks import stable_id
    from toolbox.config_io import to_dict
    from toolbox.jsonio import config_hash

    plain = {
        k: v for k, v in asdict(settings.resolved(cfg.tuning, quick)).items() if k != "workers"
    }
    return (
        Path(logs)
        / "campaigns"
        / stable_id("campaign", {"config": config_hash(to_dict(cfg)), "settings": plain})
    )


def run(args: argparse.Namespace) -> int:
    """Run or resume the campaign, write the report and print the tables or JSON."""
    from toolbox.campaign.executors import make_executor
    from toolbox.campaign.report import write_report
    from toolbox.campaign.runner import run_campaign
    from toolbox.commands.checks import check_logs, check_output_dir, check_output_file
    from toolbox.commands.common import config_from_args, print_json
    from toolbox.recording.cli_output import warnings_to_stderr
    from toolbox.recording.interrupts import InterruptGuard

    check_logs(args.logs)
    if args.out is not None:
        check_output_dir(args.out, "--out")
    if args.report is not None:
        check_output_file(args.report, "--report", create_parents=True)
    cfg = config_from_args(args)
    settings = settings_from_args(args)
    _check_size(cfg, settings.resolved(cfg.tuning, args.quick))
    folder = args.out or default_folder(cfg, settings, args.quick, args.logs)
    executor = make_executor(settings.workers, args.scheduler)
    try:
        executor.connect()  # an unreachable scheduler is refused before the folder exists
    except BaseException:
        executor.close()
        raise
    progress = PhaseProgress() if not args.json and sys.stderr.isatty() else None
    guard = InterruptGuard(once=True)
    guard.install()
    try:
        with warnings_to_stderr():
            summary = run_campaign(
                cfg, settings, folder, executor, args.quick, args.config, progress, args.logs
            )
    finally:
        executor.close()
        if progress is not None:
            progress.close()
        if guard.received is None:  # once stopped by a signal, ignore more until the exit
            guard.restore()
    report = write_report(summary, args.report or Path(folder) / "report.md", folder)
    if args.json:
        print_json(compact(summary, folder, report))
        return 0
    print(text_summary(summary, folder, report))
    return 0


#: Rough memory of one worker process and of one task's stored result, bytes.
WORKER_BYTES, TASK_BYTES = 200e6, 4096.0


def _check_size(cfg: Any, s: Any) -> None:
    """Refuse up front a campaign whose workers, tasks or draws would exhaust memory."""
    from toolbox.commands.checks import check_memory
    from toolbox.commands.common import check_trace_memory
    from toolbox.resources import check_steps
    from toolbox.tuning.size import steps_per_evaluation

    check_memory(s.workers * WORKER_BYTES, f"--workers {s.workers}")
    tasks = len(s.optimizers) * len(s.spaces) * s.seeds
    check_memory(tasks * (TASK_BYTES + 16.0 * s.budget), f"{tasks} tuning tasks")
    runs = tasks * (1 + len(s.baselines) / len(s.optimizers))
    fes = runs * (s.budget + sum(s.budget_ladder))
    check_steps(fes * steps_per_evaluation(cfg), f"the campaign ({fes:.3g} FEs)")
    check_trace_memory(cfg, s.population)
    check_trace_memory(cfg, s.robust_draws)
    _check_restarts(cfg, s)


def _check_restarts(cfg: Any, s: Any) -> None:
    """Refuse up front a budget whose screened restarts could not start an optimizer
    (or a baseline) of the campaign, at every budget it runs (``--ladder`` included)."""
    from dataclasses import replace

    from toolbox.optim import make_optimizer
    from toolbox.tuning.screen import check_restart_budget

    for budget in (s.budget, *s.budget_ladder):
        run = replace(cfg, tuning=replace(cfg.tuning, budget=budget, population=s.population))
        for name in (*s.optimizers, *s.baselines):
            check_restart_budget(run, make_optimizer(name, population=s.population), 4)


class PhaseProgress:
    """A tqdm bar of tasks per phase on stderr (tqdm, as ``sosmc tune``'s bar; the
    caller shows it only on a terminal, and tqdm is imported only then)."""

    def __init__(self) -> None:
        self.bar: Any = None
        self.phase: str | None = None

    def __call__(self, phase: str, done: int, total: int) -> None:
        if self.bar is None or phase != self.phase:
            from tqdm import tqdm

            self.close()
            self.bar = tqdm(
                total=total, desc=phase, unit="task", file=sys.stderr, dynamic_ncols=True
            )
            self.phase = phase
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def compact(summary: dict[str, Any], folder: Path, report: Path) -> dict[str, Any]:
    """The summary without the convergence curves, plus where things were written."""
    tuning = {
        space: {k: v for k, v in summ.items() if k != "convergence"}
        for space, summ in summary["tuning"].items()
    }
    return {**summary, "tuning": tuning, "folder": str(folder), "report": str(report)}


def text_summary(summary: dict[str, Any], folder: Path, report: Path) -> str:
    """The comparison tables as plain text, feasibility first."""
    parts = []
    for space, summ in summary["tuning"].items():
        parts += _space_text(space, summ)
    t = summary["tasks"]
    parts.append(f"{t['ran']} tasks ran, {t['skipped']} reused, in {summary['wall_s']:.1f} s")
    parts.append(f"campaign folder {folder}; report {report}")
    return "\n".join(parts)


def _space_text(space: str, summ: dict[str, Any]) -> list[str]:
    """One space: standings (best mean rank first), the reference's comparisons, Friedman."""
    from toolbox.campaign.report_tables import by_order
    from toolbox.commands.common import format_table

    by = "violation" if summ["ranking"]["infeasible_by"] == "violation" else "J"
    rows = []
    for name in summ["order"]:
        a = summ["algorithms"][name]
        J, bad = a["J_feasible"], a["infeasible"]
        cells = (
            (f"{J['mean']:.6f}", f"{J['std']:.2e}", f"{J['median']:.6f}") if J
            else ("none feasible", "-", "-")
        )  # fmt: skip
        worse = f"{bad[bad['by']]['mean']:.6f}" if bad else "-"
        rows.append((name, f"{a['feasible']}/{a['n']}", *cells, worse, f"{a['mean_rank']:.2f}"))
    headers = ["optimizer", "feasible", "J mean", "std", "median", f"infeasible {by}", "rank"]
    ref = summ["reference"]
    imp = [
        (r["baseline"], r["basis"], _pct(r["improvement_pct"]), _paper(r),
         r["p_holm"], r["p_equivalence_holm"] if r["p_equivalence_holm"] is not None else "-",
         r["decision"])
        for r in by_order(summ["improvement"], summ["order"], "baseline")
    ]  # fmt: skip
    fr = summ["friedman"]
    return [
        f"{space} space: winners ranked {summ['ranking']['rule']}",
        "(J mean, std, median: the feasible winners; mean J over the set points' RMSE, deg)",
        format_table(headers, rows),
        f"\n{ref} against each optimizer (paired by seed, Holm); measured %: on the basis",
        format_table(
            ["baseline", "basis", "measured %", "paper %", "p diff", "p equiv", "decision"], imp
        ),
        f"Friedman p = {fr['p_value']:.3g} ({fr['method']}, {fr['permutations']})\n"
        if fr["p_value"] is not None
        else "Friedman: n/a\n",
    ]


def _paper(row: dict[str, Any]) -> Any:
    """The paper's figure beside a comparison in J; ``-`` on another basis (the claim is
    about RMSE) or without a figure."""
    return row["paper_pct"] if row["paper_pct"] is not None and row["basis"] == "J" else "-"


def _pct(v: float | None) -> str:
    """An improvement in %, or ``-`` (a comparison decided by feasibility has none)."""
    return "-" if v is None else f"{v:.2e}"
