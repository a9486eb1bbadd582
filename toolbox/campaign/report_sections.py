"""Per-space sections of the campaign report: held out, calibration, fixed target,
budget ladder; each opens with sentences computed from its numbers."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

from toolbox.campaign.report_tables import (
    comparison_table,
    feasible_cells,
    fmt,
    friedman_line,
    infeasible_cell,
    md_table,
    share,
    standing_table,
)


def label_counts(rows: Sequence[dict[str, Any]], key: str = "decision") -> str:
    """``2 equivalent, 3 insufficient seeds``: the labels of comparison rows, counted."""
    counts = Counter(r[key] for r in rows)
    return ", ".join(f"{v} {k}" for k, v in counts.items()) or "none"


def held_out_section(summ: dict[str, Any]) -> list[str]:
    """The labelled out-of-sample comparison of one space (empty without held-out scores)."""
    oos = summ.get("out_of_sample")
    if oos is None:
        return []
    ref = summ["reference"].upper()
    plants = f"{oos['members']} fresh plants" if oos["members"] else "the nominal plant"
    algs = oos["algorithms"]
    ok = sum(a["feasible"] for a in algs.values())
    total = sum(a["n"] for a in algs.values())
    kept = oos["feasible_kept"]
    rho = oos["rank_correlation"]
    return [
        f"### Out of sample: every winner re-scored on {len(oos['noise_seeds'])} fresh noise "
        f"seeds x {plants}",
        "",
        f"Held out, {ok} of {total} winners meet the requirements on every case; of the "
        f"{kept['in_sample']} feasible in sample, {kept['out_of_sample']} stay feasible. "
        f"Rank correlation of in-sample and out-of-sample J over all runs: {fmt(rho, 3)}.",
        "",
        standing_table(summ, oos),
        "",
        f"{ref} against each optimizer out of sample ({label_counts(oos['improvement'])}):",
        "",
        comparison_table(oos["improvement"], order=oos["order"]),
        "",
        friedman_line({**summ, **oos}, " (out of sample)"),
        "",
    ]


def calibration_section(summ: dict[str, Any]) -> list[str]:
    """The calibration baselines of one space, each against every optimizer."""
    cal = summ.get("calibration")
    if not cal:
        return []
    out = ["### Calibration", ""]
    for name, c in cal.items():
        ins, oos = c["in_sample"], c["out_of_sample"]
        better = [r["optimizer"].upper() for r in ins["against"] if r["decision"] == "better"]
        out += [
            f"{name.upper()} (same budget and seeds, outside the tests above): {share(ins)} "
            f"feasible winners, J mean of the feasible ones {feasible_cells(ins)[0]}, "
            f"mean of the infeasible ones {infeasible_cell(ins, 4, named=True)}. Every "
            "optimizer against it, in sample: "
            f"{label_counts(ins['against'])}"
            + (f"; better than {name}: {', '.join(better)}." if better else
               f"; no optimizer is shown better than {name}."),
            "",
            comparison_table(ins["against"], "optimizer", summ["order"]),
            "",
        ]  # fmt: skip
        if oos is not None:
            out += [
                f"Out of sample: {share(oos)} feasible winners of {name.upper()}; "
                f"{label_counts(oos['against'])}.",
                "",
                comparison_table(oos["against"], "optimizer", summ["out_of_sample"]["order"]),
                "",
            ]
    return out


def fixed_target_section(summ: dict[str, Any]) -> list[str]:
    """FEs to come within the tolerance of the best feasible J of any run (empty without)."""
    ft = summ.get("fixed_target")
    if not ft:
        return []
    algs = ft["algorithms"]
    headers = ["optimizer", "runs that hit", "median FEs of the hits", "ERT (FEs)"]
    rows = [
        [n.upper(), f"{a['hits']}/{a['runs']}", fmt(a["median_fes"]), fmt(a["ert"])]
        for n, a in sorted(algs.items(), key=lambda kv: (kv[1]["ert"] is None, kv[1]["ert"] or 0))
    ]
    if ft["best"] == float("inf"):
        return ["### Fixed target", "", "No run found a feasible design: no target.", ""]
    hits = sum(a["hits"] for a in algs.values())
    runs = sum(a["runs"] for a in algs.values())
    return [
        "### Fixed target",
        "",
        f"{hits} of {runs} runs came within {100 * ft['tolerance']:.2g} % of the best feasible "
        f"J of any run (J* = {fmt(ft['best'], 7)}); ERT counts a run that never hits with its "
        "whole budget.",
        "",
        md_table(headers, rows),
        "",
    ]


def ladder_section(rungs: dict[str, Any] | None, baselines: Sequence[str] = ()) -> list[str]:
    """One space's budget ladder: per budget, the names by mean rank (feasibility first)
    with feasible winners, J of the feasible ones, the infeasible ones' quantity, held-out
    standing and FEs (empty without a ladder; ``baselines`` labelled as calibration)."""
    if not rungs:
        return []
    headers = ["FEs", "optimizer", "feasible", "J mean (feasible)", "J std", "J median"]
    headers += ["infeasible (mean)", "feasible held out", "J mean held out (feasible)"]
    headers += ["FEs to the run's final best (median)", "mean rank"]
    rows, lines = [], []
    for budget, cells in rungs.items():
        order = sorted(cells, key=lambda k: cells[k]["mean_rank"])
        for name in order:
            c = cells[name]
            st, ho = c["standing"], c["out_of_sample_standing"]
            label = name.upper() + (" (calibration)" if name in baselines else "")
            rows.append(
                [budget, label, share(st), *feasible_cells(st), infeasible_cell(st, named=True),
                 share(ho) if ho else "-", feasible_cells(ho)[0] if ho else "-",
                 fmt(c["fes_to_best"]["median"], 7), fmt(c["mean_rank"], 3)]
            )  # fmt: skip
        ok = sum(cells[k]["standing"]["feasible"] for k in cells)
        n = sum(cells[k]["standing"]["n"] for k in cells)
        lines.append(f"{budget} FEs: {ok}/{n} feasible winners, best rank {order[0].upper()}")
    return [
        "### Budget ladder",
        "",
        "The same runs repeated at each budget of `[campaign] budget_ladder`: "
        + "; ".join(lines)
        + ".",
        "",
        md_table(headers, rows),
        "",
    ]
