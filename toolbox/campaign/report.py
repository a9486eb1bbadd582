"""The campaign report: markdown tables and PNG figures, generated from the summary."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from toolbox.campaign.plots import convergence_plot, spread_plot
from toolbox.campaign.report_claims import claims_section
from toolbox.campaign.report_sections import (
    calibration_section,
    fixed_target_section,
    held_out_section,
    label_counts,
    ladder_section,
)
from toolbox.campaign.report_tables import (
    friedman_line,
    improvement_table,
    md_table,
    setpoint_table,
    standing_table,
)
from toolbox.campaign.report_text import (
    chattering_intro,
    chattering_outro,
    findings_section,
    robustness_intro,
    setup_section,
)


def space_section(space: str, summ: dict[str, Any], conv: str) -> list[str]:
    """One space: standings, set points, the reference's comparisons, Friedman, the
    convergence figure, then held out, calibration, fixed target."""
    ref = summ["reference"].upper()
    return [
        f"## {space.capitalize()} space",
        "",
        f"Winners ranked {summ['ranking']['rule']}; optimizers by mean rank.",
        "",
        standing_table(summ),
        "",
        setpoint_table(summ),
        "",
        f"{ref} against each optimizer ({label_counts(summ['improvement'])}); measured % is "
        f"`100 (other - {ref}) / other` of the basis's mean over the pairs compared:",
        "",
        improvement_table(summ),
        "",
        friedman_line(summ),
        "",
        conv,
        "",
        *held_out_section(summ),
        *calibration_section(summ),
        *fixed_target_section(summ),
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
        parts += space_section(space, summ, _image(conv, path, f"convergence, {space}"))
        parts += ladder_section(summary.get("ladder", {}).get(space), settings["baselines"])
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


def _image(png: Path, report: Path, alt: str) -> str:
    """A markdown image link relative to the report."""
    return f"![{alt}]({Path(os.path.relpath(png, report.parent)).as_posix()})"
