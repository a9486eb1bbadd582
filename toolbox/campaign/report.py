"""The campaign report: markdown tables and PNG figures, generated from the summary."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from toolbox.campaign.plots import convergence_plot, spread_plot
from toolbox.campaign.report_text import (
    chattering_intro,
    chattering_outro,
    claims_section,
    findings_section,
    robustness_intro,
    setup_section,
)


def fmt(v: Any, digits: int = 4) -> str:
    """A table cell: floats with ``digits`` significant digits, None/NaN as ``-``."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def md_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(fmt(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def algorithm_table(summ: dict[str, Any]) -> str:
    """Per algorithm: J and every set point's RMSE as mean, std, median (deg)."""
    scen = summ["scenarios"]
    headers = ["optimizer", "J mean", "J std", "J median"]
    headers += [f"{s} mean / std / median" for s in scen]
    rows = []
    for name, a in summ["algorithms"].items():
        J = a["J"]
        cells = [
            f"{fmt(c['mean'], 6)} / {fmt(c['std'], 2)} / {fmt(c['median'], 6)}"
            for c in (a["setpoints"][s] for s in scen)
        ]
        rows.append(
            [name.upper(), fmt(J["mean"], 7), fmt(J["std"], 3), fmt(J["median"], 7), *cells]
        )
    return md_table(headers, rows)


def improvement_table(summ: dict[str, Any]) -> str:
    """The reference's improvement over each baseline next to the paper's figure."""
    scen = summ["scenarios"]
    headers = ["baseline", "measured %", "paper %", *[f"{s} %" for s in scen]]
    headers += ["p (Wilcoxon, Holm)", f"{summ['reference'].upper()} wins", "claim"]
    rows = [
        [
            r["baseline"].upper(),
            fmt(r["improvement_pct"], 3),
            fmt(r["paper_pct"]),
            *[fmt(r["setpoints_pct"][s], 3) for s in scen],
            fmt(r["p_holm"], 3),
            f"{r['reference_wins']}/{summ['algorithms'][r['baseline']]['J']['n']}",
            r["verdict"],
        ]
        for r in summ["improvement"]
    ]
    return md_table(headers, rows)


def held_out_section(summ: dict[str, Any]) -> list[str]:
    """The labelled out-of-sample comparison of one space (empty without held-out scores)."""
    oos = summ.get("out_of_sample")
    if oos is None:
        return []
    ref = summ["reference"].upper()
    plants = f"{oos['members']} fresh plants" if oos["members"] else "the nominal plant"
    headers = ["optimizer", "J mean (out of sample)", "J std", "J median"]
    algs = [
        [n.upper(), fmt(a["J"]["mean"], 7), fmt(a["J"]["std"], 3), fmt(a["J"]["median"], 7)]
        for n, a in oos["algorithms"].items()
    ]
    imp_headers = ["baseline", "measured %", "p (Wilcoxon, Holm)", "decision", "claim"]
    imp = [
        [r["baseline"].upper(), fmt(r["improvement_pct"], 3), fmt(r["p_holm"], 3),
         r["decision"], r["verdict"]]
        for r in oos["improvement"]
    ]  # fmt: skip
    rho = oos["rank_correlation"]
    return [
        f"### Out of sample: every winner re-scored on {len(oos['noise_seeds'])} fresh noise "
        f"seeds x {plants}",
        "",
        "Verdicts on costs tuning never saw. A difference of mean J under the "
        "equivalence margin is a *tie*; *insufficient seeds* means no Holm-adjusted "
        "Wilcoxon p-value could reach 5 % with this many seeds.",
        "",
        md_table(headers, algs),
        "",
        f"{ref}'s improvement out of sample:",
        "",
        md_table(imp_headers, imp),
        "",
        _friedman_line({**summ, **oos}).replace("Friedman test", "Friedman test (out of sample)"),
        f"Rank correlation of in-sample and out-of-sample J over all runs: {fmt(rho, 3)}.",
        "",
    ]


def calibration_section(summ: dict[str, Any]) -> list[str]:
    """The calibration baselines of one space (empty without any)."""
    cal = summ.get("calibration")
    if not cal:
        return []
    ref = summ["reference"].upper()
    headers = ["baseline", "J mean", f"{ref} better by %", "decision"]
    headers += ["J mean (out of sample)", f"{ref} better by % (out of sample)", "decision (oos)"]
    rows = []
    for name, c in cal.items():
        ins, oos = c["in_sample"], c["out_of_sample"] or {}
        rows.append(
            [name.upper() + " (calibration)", fmt(ins["J"]["mean"], 7),
             fmt(ins["improvement_pct"], 3), ins["decision"],
             fmt(oos.get("J", {}).get("mean"), 7), fmt(oos.get("improvement_pct"), 3),
             oos.get("decision", "-")]
        )  # fmt: skip
    return [
        "### Calibration",
        "",
        "Baselines tuned with the same budget and seeds, outside the tests above: "
        "an optimizer that does not beat random search is not shown to be better.",
        "",
        md_table(headers, rows),
        "",
    ]


def fixed_target_section(summ: dict[str, Any]) -> list[str]:
    """FEs to come within the tolerance of the best J of any run (empty without)."""
    ft = summ.get("fixed_target")
    if not ft:
        return []
    headers = ["optimizer", "runs that hit", "median FEs of the hits", "ERT (FEs)"]
    rows = [
        [n.upper(), f"{a['hits']}/{a['runs']}", fmt(a["median_fes"]), fmt(a["ert"])]
        for n, a in ft["algorithms"].items()
    ]
    return [
        "### Fixed target",
        "",
        f"FEs to come within {100 * ft['tolerance']:.2g} % of the best J of any run "
        f"(J* = {fmt(ft['best'], 7)}); ERT counts a run that never hits with its whole "
        "budget.",
        "",
        md_table(headers, rows),
        "",
    ]


def ladder_section(rungs: dict[str, Any] | None, baselines: Sequence[str] = ()) -> list[str]:
    """One space's budget ladder: J, held-out J and FEs per optimizer and budget (empty
    without a ladder; ``baselines`` are labelled as calibration rows)."""
    if not rungs:
        return []
    headers = ["optimizer", "FEs", "J mean", "J std", "J mean (out of sample)"]
    headers.append("FEs to the run's final best (median)")
    rows = []
    for name in dict.fromkeys(n for cells in rungs.values() for n in cells):
        label = name.upper() + (" (calibration)" if name in baselines else "")
        for c in (cells[name] for cells in rungs.values() if name in cells):
            oos = (c["out_of_sample"] or {}).get("mean")
            J = c["J"]
            rows.append(
                [label, fmt(c["fes"]["mean"], 7), fmt(J["mean"], 7), fmt(J["std"], 3),
                 fmt(oos, 7), fmt(c["fes_to_best"]["median"], 7)]
            )  # fmt: skip
    return [
        "### Budget ladder",
        "",
        "The same runs (seeds, optimizers and baselines) repeated at each budget of "
        "`[campaign] budget_ladder`: whether a ranking holds as the budget grows. A run "
        "whose final best comes late was still improving.",
        "",
        md_table(headers, rows),
        "",
    ]


def robustness_table(rob: dict[str, Any]) -> str:
    """Success rate, RMSE spread and eq. 15 pass rates per controller."""
    headers = ["controller", "success", "mean J", "std", "95th pct", "Levant", "Moreno-Osorio"]
    rows = [
        [
            r["controller"],
            f"{100 * r['success_rate']:.0f} %",
            r["rmse_mean"],
            r["rmse_std"],
            r["rmse_p95"],
            f"{100 * r['levant_rate']:.0f} %",
            f"{100 * r['moreno_osorio_rate']:.0f} %",
        ]
        for r in rob["rows"]
    ]
    return md_table(headers, rows)


def chattering_table(rows: Sequence[dict[str, Any]]) -> str:
    """Mean over the scenarios of each chattering metric, per law."""
    headers = [
        "law",
        "RMSE deg",
        "rudder TV deg",
        "RMS rudder rate deg/s",
        "HF energy",
        "saturated",
        "diverged",
    ]

    def mean(v: list[float]) -> float:
        return sum(v) / len(v)

    body = [
        [
            r["label"],
            mean(r["rmse_deg"]),
            mean(r["rudder_tv_deg"]),
            mean(r["rudder_rate_rms_deg_s"]),
            mean(r["hf_energy_fraction"]),
            mean(r["saturated_fraction"]),
            any(r["diverged"]),
        ]
        for r in rows
    ]
    return md_table(headers, body)


def write_report(summary: dict[str, Any], path: str | Path, folder: str | Path) -> Path:
    """Write the markdown report and its figures (``<report dir>/figures/results_*.png``)."""
    path = Path(path)
    figdir = path.parent / "figures"
    parts = [*setup_section(summary, folder)]
    settings = summary["settings"]
    for space, summ in summary["tuning"].items():
        conv = convergence_plot(space, summ, figdir / f"results_convergence_{space}.png")
        parts += [
            f"## {space.capitalize()} space",
            "",
            algorithm_table(summ),
            "",
            f"{summ['reference'].upper()}'s improvement in mean RMSE over each "
            "baseline, `100 (baseline - ref) / baseline`:",
            "",
            improvement_table(summ),
            "",
            _friedman_line(summ),
            "",
            _image(conv, path, f"convergence, {space}"),
            "",
            *held_out_section(summ),
            *calibration_section(summ),
            *fixed_target_section(summ),
            *ladder_section(summary.get("ladder", {}).get(space), settings["baselines"]),
        ]
    spread = spread_plot(summary["tuning"], figdir / "results_spread.png")
    parts += ["## Spread of the final cost", "", _image(spread, path, "final J per run"), ""]
    parts += findings_section(summary)
    if summary["robustness"]["rows"]:
        parts += ["## Robustness", "", *robustness_intro(summary)]
        parts += [robustness_table(summary["robustness"]), ""]
    if summary["chattering"]:
        parts += ["## Chattering", "", *chattering_intro(summary)]
        parts += [chattering_table(summary["chattering"]), ""]
        parts += chattering_outro(summary["chattering"], summary["objective_rho"])
    parts += claims_section(summary)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts).rstrip() + "\n")
    return path


def _friedman_line(summ: dict[str, Any]) -> str:
    """One sentence: the Friedman statistic, p-value and mean ranks."""
    fr = summ["friedman"]
    ranks = ", ".join(
        f"{n.upper()} {r:.2f}" for n, r in zip(summ["algorithms"], fr["mean_ranks"], strict=True)
    )
    if fr["p_value"] is None:
        return f"Friedman test: not applicable. Mean ranks (1 = best): {ranks}."
    return (
        f"Friedman test over the {len(summ['algorithms'])} optimizers (blocks = seeds): "
        f"chi^2 = {fr['statistic']:.3g}, p = {fr['p_value']:.3g}. Mean ranks (1 = best): "
        f"{ranks}."
    )


def _image(png: Path, report: Path, alt: str) -> str:
    """A markdown image link relative to the report."""
    return f"![{alt}]({Path(os.path.relpath(png, report.parent)).as_posix()})"
