"""``sosmc compare-laws``: tune sosmc, fosmc and pid alike and compare them in one table.

The work is :func:`toolbox.tuning.compare_laws.compare_laws`; this command
formats :meth:`~toolbox.tuning.compare_laws.LawComparison.to_dict`.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

HELP = "tune sosmc, fosmc and pid with the same optimizer, budget and seed; one table"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc compare-laws``."""
    from toolbox.commands.options import add_config_argument, add_profile_argument

    add_profile_argument(parser)
    add_config_argument(parser)
    parser.add_argument("--optimizer", default=None, help="sar, ga, ff, gwo, abc or gso")
    parser.add_argument("--budget", type=int, default=None, help="function evaluations per law")
    parser.add_argument("--population", type=int, default=None, help="population size")
    parser.add_argument("--seed", type=int, default=None, help="optimizer seed")
    parser.add_argument("--backend", default="auto", help="auto, compiled or numpy")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    """Tune the three laws and print the table (or JSON)."""
    from toolbox.commands.common import config_from_args, print_json
    from toolbox.tuning.compare_laws import compare_laws

    cmp = compare_laws(
        config_from_args(args),
        optimizer=args.optimizer,
        budget=args.budget,
        population=args.population,
        seed=args.seed,
        backend=args.backend,
    )
    rep = cmp.to_dict()
    if args.json:
        print_json(rep)
        return 0
    print(format_comparison(rep))
    return 0


def _margin(m: dict[str, Any]) -> str:
    """``-12 % (overshoot_pct)``: the smallest relative margin and its requirement."""
    if math.isnan(m["min_margin"]):
        return "-"
    return f"{100.0 * m['min_margin']:+.0f} % ({m['binding']})"


def _yes(m: dict[str, Any]) -> str:
    return "yes" if m["deployable"] else "no"


def _verdicts(rows: list[dict[str, Any]]) -> list[str]:
    """Per law: what it needs, and its tuning result's verdict with the reasons."""
    from toolbox.control.needs import needs_text

    lines = []
    for r in rows:
        law = r["controller"]
        lines.append(f"{law} needs: {needs_text(r['needs'])}")
        basis = r.get("deployable_basis") or "basis not stated"
        if r["deployable"]:
            lines.append(f"{law}: deployable ({basis})")
        else:
            reasons = "; ".join(r["deployable_reasons"]) or "no reason given"
            lines.append(f"{law}: NOT deployable ({basis}): {reasons}")
    return lines


def format_comparison(rep: dict[str, Any]) -> str:
    """The plain-text report of a ``compare-laws`` dict: settings, table, legend."""
    from toolbox.commands.common import format_table, requirements_mode_text

    headers = [
        "law", "gains", "J in", "RMSE deg", "J out mean", "J out worst",
        "min margin in", "min margin out", "deploy in", "deploy out", "deployable",
        "rate RMS deg/s", "travel deg",
    ]  # fmt: skip
    rows = [
        [
            r["controller"],
            " ".join(f"{k}={v:.3g}" for k, v in r["gains"].items()),
            r["cost"],
            r["rmse_deg"],
            r["oos_mean"],
            r["oos_worst"],
            _margin(r["in_sample"]),
            _margin(r["out_of_sample"]),
            _yes(r["in_sample"]),
            _yes(r["out_of_sample"]),
            _yes(r),
            r["rudder_rate_rms_deg_s"],
            r["rudder_travel_deg"],
        ]
        for r in rep["rows"]
    ]
    mode = requirements_mode_text(rep["requirements_mode"])
    head = (
        f"{rep['optimizer']} on the {rep['space']} space of each law, budget {rep['budget']} "
        f"FEs, population {rep['population']}, seed {rep['seed']}; requirements {mode}"
    )
    legend = (
        "min margin: smallest (limit - value) / limit over the active requirements, worst "
        "over scenarios x plants (negative: violated), and the requirement that binds; "
        "deploy in / out: the requirements on the tuning plants / held-out plants; "
        "deployable: the tuning result's own verdict; "
        "rudder effort on the nominal plant, mean over the scenarios"
    )
    verdicts = "\n".join(_verdicts(rep["rows"]))
    return f"{head}\n\n{format_table(headers, rows)}\n\n{verdicts}\n\n{legend}"
