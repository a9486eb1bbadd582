"""Markdown of a law comparison: what each law needs, its verdict, what the model changes.

The pieces of ``docs/design.md`` (``experiments/design_report.py``) that speak of
the laws side by side. They read plain dicts: the rows of
:meth:`~toolbox.tuning.compare_laws.LawComparison.to_dict` and the tuning
results' :meth:`~toolbox.tuning.result.TuningResult.to_dict`, so every sentence comes
from the numbers it reports. Deployability is always the tuning result's own verdict
(``deployable``, ``deployable_reasons``, ``certificate`` when present).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from toolbox.tables import md_table as table

#: Display names of the laws.
LAW_NAMES = {"sosmc": "super-twisting SMC", "fosmc": "first-order SMC", "pid": "PID"}
#: Requirements the ablation table shows, with their short heads.
ABLATION_REQUIREMENTS = (
    ("overshoot_pct", "overshoot %"),
    ("final_max_abs_error_deg", "max abs(e) deg"),
    ("final_rudder_p2p_deg", "rudder p2p deg"),
    ("rudder_rate_rms_deg_s", "RMS rate deg/s"),
)


def fmt(v: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits (``-`` for NaN: does not apply)."""
    v = float(v)  # also JSON's "inf" / "nan"
    return "-" if math.isnan(v) else f"{v:.{digits}g}"


def yes(flag: bool) -> str:
    """``yes`` / ``no``."""
    return "yes" if flag else "no"


def gains_text(gains: dict[str, float]) -> str:
    """``lam = 0.5, mu1 = 0.5``."""
    return ", ".join(f"{k} = {fmt(v)}" for k, v in gains.items())


def verdict_basis(rows: Sequence[dict[str, Any]]) -> str:
    """What the rows' ``deployable`` rests on (their ``deployable_basis``; with a
    certificate, its size and level as well)."""
    bases = list(dict.fromkeys(r.get("deployable_basis") or "not stated" for r in rows))
    text = "; ".join(bases)
    cert = next((r["certificate"] for r in rows if r.get("certificate")), None)
    if cert is not None and "certificate" not in text:
        text += (
            f": violation probability <= {fmt(cert['epsilon'])} at confidence "
            f"{fmt(cert['confidence'])} on {cert['plants']} fresh plants"
        )
    return text


def needs_table(rows: Sequence[dict[str, Any]]) -> str:
    """What each law reads besides its gains (``needs`` of the compare-laws rows)."""
    heads = ["law", "gains", "measured", "reference", "nominal model", "settings"]
    body = []
    for r in rows:
        n = r["needs"]
        settings = ", ".join(f"{k} = {v}" for k, v in n["settings"].items()) or "-"
        body.append(
            [
                LAW_NAMES[r["controller"]],
                ", ".join(n["gains"]),
                ", ".join(n["measured"]),
                ", ".join(n["reference"]),
                ", ".join(n["model"]) or "none",
                settings,
            ]
        )
    return "What each law needs besides its gains:\n\n" + table(heads, body)


def certificate_text(cert: dict[str, Any] | None) -> str:
    """`` (certificate: 11 of 700 fresh plants break a requirement, bound 0.0267 against 0.05)``."""
    if not cert:
        return ""
    return (
        f" (certificate: {cert['violations']} of {cert['plants']} fresh plants break a "
        f"requirement, bound {fmt(cert['violation_rate_upper'], 3)} against "
        f"{fmt(cert['epsilon'])})"
    )


def broken_text(cert: dict[str, Any]) -> str:
    """The requirements broken on certificate plants: ``overshoot_pct 9 (worst 7.1)``
    (plants breaking it and its worst value over every case), ``none`` when none is."""
    rows = [r for r in cert["requirements"] if r["violations"]]
    parts = [f"{r['name']} {r['violations']} (worst {fmt(r['worst'], 3)})" for r in rows]
    return "; ".join(parts) or "none"


def certificate_table(rows: Sequence[dict[str, Any]]) -> str:
    """Per law: the nominal plant's verdict, the certificate's count, bound and verdict,
    ``deployable`` and the requirements broken on the certificate's plants (``-`` for a
    law whose result has no certificate)."""
    heads = ["law", "nominal plant meets every requirement", "violating plants / N"]
    heads += ["bound at confidence", "certified (bound <= epsilon)", "deployable"]
    heads += ["requirements broken on certificate plants (plants, worst value)"]
    body = []
    for r in rows:
        cert = r.get("certificate")
        if not cert:
            body.append([LAW_NAMES[r["controller"]], "-", "-", "-", "-", yes(r["deployable"]), "-"])
            continue
        body.append(
            [
                LAW_NAMES[r["controller"]],
                yes(bool(cert["nominal"]["deployable"])),
                f"{cert['violations']} / {cert['plants']}",
                f"{fmt(cert['violation_rate_upper'], 3)} at {fmt(cert['confidence'])}",
                f"{yes(cert['certified'])} (epsilon {fmt(cert['epsilon'])})",
                "**yes**" if r["deployable"] else "no",
                broken_text(cert),
            ]
        )
    return table(heads, body)


def deployability_lines(rows: Sequence[dict[str, Any]]) -> str:
    """Per law: deployable or not, with the tuning result's reasons and certificate."""
    lines = []
    for r in rows:
        name = LAW_NAMES[r["controller"]]
        if r["deployable"]:
            lines.append(f"- {name}: deployable{certificate_text(r.get('certificate'))}.")
            continue
        cert = r.get("certificate")
        # the certificate's own reasons name the nominal plant's ("nominal plant: ...")
        why = "; ".join(cert["reasons"] if cert else r["deployable_reasons"]) or "no reason given"
        lines.append(f"- {name}: not deployable: {why}.")
    return "\n".join(lines) + "\n"


def _worst(block: dict[str, Any] | None, name: str) -> str:
    """The value of requirement ``name`` in a requirements block (``-`` when absent)."""
    if not block:
        return "-"
    value = next((r["value"] for r in block["requirements"] if r["name"] == name), math.nan)
    return fmt(value, 3)


def ablation_table(forms: Sequence[dict[str, Any]]) -> str:
    """One row per tuned law form: its settings, gains, J, verdict and worst requirement
    values in sample / held out.

    Each form is ``{"controller", "settings", "row", "tune"}``: the law, its schedule
    settings, its compare-laws row and its tuning result's dict.
    """
    heads = ["law", "settings", "tuned gains", "J", "J held out", "deployable"]
    heads += [f"{head} in / out" for _, head in ABLATION_REQUIREMENTS]
    body = []
    for f in forms:
        row, rep = f["row"], f["tune"]
        settings = ", ".join(f"{k} {v}" for k, v in f["settings"].items())
        cells = [LAW_NAMES[f["controller"]], settings, gains_text(row["gains"]), fmt(row["cost"])]
        cells += [fmt(row["oos_mean"]), yes(row["deployable"])]
        cells += [
            f"{_worst(rep.get('in_sample'), n)} / {_worst(rep.get('out_of_sample'), n)}"
            for n, _ in ABLATION_REQUIREMENTS
        ]
        body.append(cells)
    return table(heads, body)


def total_violation(rep: dict[str, Any], block: str) -> float:
    """``sum max(0, value - limit) / limit`` over the finite limits of a result's block."""
    reqs = (rep.get(block) or {}).get("requirements", [])
    out = 0.0
    for r in reqs:
        limit, value = float(r["limit"]), float(r["value"])
        if math.isfinite(limit) and not math.isnan(value):
            out += max(0.0, value - limit) / limit
    return out


def ablation_summary(forms: Sequence[dict[str, Any]]) -> str:
    """Sentences from the ablation: per law, which form violates least held out."""
    parts = []
    for law in dict.fromkeys(f["controller"] for f in forms):
        mine = [f for f in forms if f["controller"] == law]
        if len(mine) < 2:
            continue
        scored = sorted(mine, key=lambda f: total_violation(f["tune"], "out_of_sample"))
        best, worst = scored[0], scored[-1]
        low, high = (fmt(total_violation(f["tune"], "out_of_sample"), 3) for f in (best, worst))
        deployable = [f for f in mine if f["row"]["deployable"]]
        verdict = (
            f"{len(deployable)} of its {len(mine)} forms deployable"
            if deployable
            else f"none of its {len(mine)} forms deployable"
        )
        parts.append(
            f"{LAW_NAMES[law]}: {verdict}; the least held-out violation (sum of relative "
            f"excesses {low}) with {_settings(best)}, the most ({high}) with "
            f"{_settings(worst)}."
        )
    return " ".join(parts)


def _settings(form: dict[str, Any]) -> str:
    return ", ".join(f"{k} {v}" for k, v in form["settings"].items())


def ablation_section(forms: Sequence[dict[str, Any]]) -> str:
    """The baselines with and without the nominal model, tuned alike (markdown section)."""
    head = "## 8. What the nominal model changes (the baselines tuned without it)\n\n"
    if not forms:
        return head + "Not run (`--no-ablation`).\n"
    return (
        head + "Each baseline tuned as in section 2 (same optimizer, budget, population, seed, "
        "ensemble and requirements), with the profile's settings and with the nominal model "
        "taken away (`schedule none`: the gains act on the rudder at every speed; PID "
        "`feedforward none`). Worst over set points x plants, in sample / held out (the "
        "rudder peak-to-peak as the requirement counts it, section 1). These "
        "are tuning and held-out numbers: the profile's settings were not chosen from them "
        "(they give every law the super-twisting law's information).\n\n"
        + ablation_table(forms)
        + "\n\n"
        + ablation_summary(forms)
        + "\n"
    )
