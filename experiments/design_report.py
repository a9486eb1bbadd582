"""Write ``docs/design.md``: the engineering design of each law for REMUS 100.

Run from the repository root: ``python experiments/design_report.py [--budget N]``
(tens of minutes: every law at the profile's budget). It tunes sosmc, fosmc and pid on the
``engineering`` profile with one optimizer, budget and seed
(:func:`toolbox.tuning.compare_laws.compare_laws`; the profile gives every law the
same nominal model: the baselines speed-scheduled, PID with model feed-forward),
says what each law needs and whether it is deployable by its tuning result's own
verdict (certified, once the results carry a certificate), draws their step responses
with the rate-limited rudder (``docs/figures/design_<law>.png``), traces the
trade-off curve (``sosmc pareto``), tunes the super-twisting law on the
``paper`` profile, compares the two verdicts, and tunes the baselines again without
the nominal model (section 8; ``--no-ablation`` skips it). ``--save-data FILE``
keeps the collected numbers, ``--from-data FILE`` rebuilds the document from them.
The document is generated, never edited by hand; :func:`build_markdown` turns
the collected numbers (plain dicts) into it.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from toolbox.tuning.laws_report import (
    LAW_NAMES,
    ablation_section,
    certificate_table,
    deployability_lines,
    fmt,
    gains_text,
    needs_table,
    table,
    verdict_basis,
    yes,
)

OUT = Path("docs/design.md")
FIGURES = Path("docs/figures")
#: The baselines' forms tuned beside the profile's own (``--ablation``): law and the
#: ``[controller.<law>]`` settings that differ, the nominal model taken away step by step.
ABLATIONS: tuple[tuple[str, dict[str, str]], ...] = (
    ("fosmc", {"schedule": "none"}),
    ("pid", {"schedule": "speed", "feedforward": "none"}),
    ("pid", {"schedule": "none", "feedforward": "none"}),
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Budgets and seeds of the report."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--optimizer", default="sar", help="optimizer of every tuning run")
    p.add_argument(
        "--budget",
        type=int,
        default=None,
        help="FEs per law (default: the engineering profile's [tuning] budget, as compare-laws)",
    )
    p.add_argument("--paper-budget", type=int, default=2000, help="FEs of the paper tuning")
    p.add_argument("--seed", type=int, default=0, help="optimizer seed of every run")
    p.add_argument("--pareto-points", type=int, default=6, help="points of the trade-off curve")
    p.add_argument("--pareto-budget", type=int, default=400, help="FEs per trade-off point")
    p.add_argument("--out", type=Path, default=OUT, help="markdown file to write")
    p.add_argument("--save-data", type=Path, help="also write the collected numbers (JSON) here")
    p.add_argument(
        "--from-data",
        type=Path,
        help="build the document from numbers saved by --save-data (no tuning)",
    )
    p.add_argument(
        "--no-ablation",
        dest="ablation",
        action="store_false",
        help="skip tuning the baselines without the nominal model",
    )
    return p.parse_args(argv)


# ----------------------------------------------------------------------------- collect


def profile_settings(cfg: Any) -> dict[str, Any]:
    """The engineering problem in a few numbers (plant, rudder, ensemble, held-out set)."""
    p, r = cfg.plant, cfg.robust
    return {
        "coefficients": p.coefficients,
        "speed": p.speed,
        "rudder_max_deg": p.rudder_max_deg,
        "rudder_rate_max_deg_s": p.rudder_rate_max_deg_s,
        "scenarios": list(cfg.simulation.scenarios),
        "members": r.members,
        "aggregate": r.aggregate,
        "oos_noise_seeds": r.oos_noise_seeds,
        "oos_members": r.oos_members,
        "p2p_basis": cfg.requirements.p2p_basis,
        "tuning_margin": cfg.requirements.tuning_margin,
        "noise_seeds": r.noise_seeds,
        "noise_pairing": r.noise_pairing,
        "sosmc_discretisation": cfg.controller.sosmc.discretisation,
        "pid_schedule": cfg.controller.pid.schedule,
        "pid_feedforward": cfg.controller.pid.feedforward,
        "fosmc_schedule": cfg.controller.fosmc.schedule,
        "design_speed": cfg.controller.design_speed,
        "screen_members": r.screen_members,
        "screen_restarts": r.screen_restarts,
        "certificate_after_tune": cfg.certificate.after_tune,
        "certificate_plants": cfg.certificate.size,
        "certificate_epsilon": cfg.certificate.epsilon,
        "certificate_confidence": cfg.certificate.confidence,
    }


def noise_phrase(p: dict[str, Any]) -> str:
    """How the tuning plants meet the sensor-noise realisations (empty for one)."""
    k = p.get("noise_seeds", 1)
    if k <= 1:
        return ""
    if p.get("noise_pairing") == "cycle":
        if k == p["members"]:
            return ", each on its own sensor-noise realisation"
        return f", plant m on noise realisation m mod {k}"
    return f", each on {k} sensor-noise realisations"


def step_figures(cmp: Any, figures: Path) -> dict[str, str]:
    """Step responses of each tuned law (simulator's own plot); paths relative to docs/."""
    from toolbox.sim.plots import plot_step_responses

    out = {}
    for res in cmp.results:
        path = figures / f"design_{res.controller}.png"
        title = f"{LAW_NAMES[res.controller]}, engineering design (rate-limited rudder)"
        plot_step_responses(res.loop.simulate(res.best_gains[None, :]), path, title)
        out[res.controller] = f"figures/{path.name}"
    return out


def pareto_data(args: argparse.Namespace, figures: Path) -> tuple[dict[str, Any] | None, str]:
    """``sosmc pareto --json`` of the super-twisting law and its command, or None and why
    not; its PNG is copied to ``figures`` (``figure``: the path relative to docs/)."""
    cmd = ["pareto", "--profile", "engineering", "--points", str(args.pareto_points)]
    cmd += ["--budget", str(args.pareto_budget), "--optimizer", args.optimizer]
    cmd += ["--seed", str(args.seed)]
    with tempfile.TemporaryDirectory() as logs:
        argv = [sys.executable, "-m", "toolbox", *cmd, "--logs", logs, "--json"]
        proc = subprocess.run(argv, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            line = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            return None, f"not traced: `sosmc pareto` exited {proc.returncode} ({line})."
        data = json.loads(proc.stdout)
        if data.get("png"):
            figures.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(data["png"], figures / "pareto_sosmc.png")
            data["figure"] = f"{figures.name}/pareto_sosmc.png"
    return data, " ".join(cmd)


def collect(args: argparse.Namespace) -> dict[str, Any]:
    """Run every tuning of the report; the plain-dict input of :func:`build_markdown`."""
    from toolbox.profiles import load_profile
    from toolbox.tuning.compare_laws import compare_laws
    from toolbox.tuning.run import tune

    start = time.perf_counter()
    eng = load_profile("engineering")
    cmp = compare_laws(eng, optimizer=args.optimizer, budget=args.budget, seed=args.seed)
    paper = tune(
        load_profile("paper"), "sosmc", args.optimizer, budget=args.paper_budget, seed=args.seed
    )
    pareto, pareto_note = pareto_data(args, args.out.parent / FIGURES.name)
    forms = ablation_forms(eng, cmp, args) if args.ablation else []
    return {
        "profile": profile_settings(eng),
        "comparison": cmp.to_dict(),
        "tunes": {res.controller: res.to_dict() for res in cmp.results},
        "figures": step_figures(cmp, args.out.parent / FIGURES.name),
        "paper": paper.to_dict(),
        "pareto": pareto,
        "pareto_note": pareto_note,
        "ablation": forms,
        "elapsed_s": time.perf_counter() - start,
    }


def _form(law: str, row: Any, rep: dict[str, Any]) -> dict[str, Any]:
    """One law form of the ablation: its schedule settings, compare-laws row and result."""
    keep = ("schedule", "feedforward")
    settings = {k: v for k, v in row["needs"]["settings"].items() if k in keep}
    return {"controller": law, "settings": settings, "row": row, "tune": rep}


def ablation_forms(eng: Any, cmp: Any, args: argparse.Namespace) -> list[dict[str, Any]]:
    """The profile's baselines and their :data:`ABLATIONS`, each tuned as compare-laws
    tunes (same optimizer, budget, population and seed), in table order."""
    from dataclasses import replace

    from toolbox.tuning.compare_laws import compare_laws

    rows = {r["controller"]: r for r in cmp.to_dict()["rows"]}
    reps = {res.controller: res.to_dict() for res in cmp.results}
    forms = [_form(law, rows[law], reps[law]) for law in ("fosmc", "pid") if law in rows]
    for law, options in ABLATIONS:
        c = eng.controller
        cfg = replace(eng, controller=replace(c, **{law: replace(getattr(c, law), **options)}))
        one = compare_laws(
            cfg, (law,), optimizer=args.optimizer, budget=args.budget, seed=args.seed
        )
        forms.append(_form(law, one.to_dict()["rows"][0], one.results[0].to_dict()))
    return sorted(forms, key=lambda f: f["controller"])


# ----------------------------------------------------------------------------- markdown


def problem_section(d: dict[str, Any]) -> str:
    """Section 1: the engineering problem."""
    p, c = d["profile"], d["comparison"]
    req = next(iter(d["tunes"].values()))["requirements"]
    limits = ", ".join(
        f"{r['name']} <= {fmt(r['limit'])}" for r in req if math.isfinite(float(r["limit"]))
    )
    plants = f"{p['oos_members']} fresh plants" if p["oos_members"] else "the nominal plant"
    need = {"excess": "its linear model", "excess_exact": "the nonlinear plant"}
    basis = (
        "; the rudder peak-to-peak counts beyond what each plant needs to hold the "
        f'disturbance ({need[p["p2p_basis"]]}, `p2p_basis = "{p["p2p_basis"]}"`)'
        if p.get("p2p_basis") in need
        else ""
    )
    margin = p.get("tuning_margin", 0.0)
    if margin:
        basis += f"; tuning aims {fmt(100 * margin)} % inside every limit"
    return (
        "## 1. The problem (profile `engineering`)\n\n"
        f"- plant: `{p['coefficients']}` at {fmt(p['speed'])} m/s; rudder limited to "
        f"+-{fmt(p['rudder_max_deg'])} deg and {fmt(p['rudder_rate_max_deg_s'])} deg/s\n"
        f"- set points: {', '.join(p['scenarios'])}\n"
        f"- super-twisting law: {p.get('sosmc_discretisation', 'explicit')} discretisation\n"
        f"- {schedule_phrase(p)}\n"
        f"- robust ensemble: cost and requirements over {p['members']} plants{noise_phrase(p)} "
        f"(cost: {p['aggregate']} over them)\n"
        f"- requirements ({c['requirements_mode']}d), worst over set points x plants: "
        f"{limits}{basis}\n"
        f"- held out: {p['oos_noise_seeds']} fresh noise seeds x {plants}, never seen by tuning\n"
        f"- tuning: {c['optimizer']} on the {c['space']} space of each law, {c['budget']} FEs, "
        f"population {c['population']}, seed {c['seed']} (the same for every law)"
        f"{screen_phrase(p)}\n"
        f"{certificate_phrase(p)}"
    )


def screen_phrase(p: dict[str, Any]) -> str:
    """The screened restarts of the tuning (empty when off)."""
    if not p.get("screen_members"):
        return ""
    return (
        f", the budget split over {p['screen_restarts']} restarts of which the one "
        f"breaking the tuning constraint on the fewest of {p['members']} + "
        f"{p['screen_members']} tuning plants is kept"
    )


def certificate_phrase(p: dict[str, Any]) -> str:
    """The certificate of every tuned design (empty when tune does not certify)."""
    if not p.get("certificate_after_tune"):
        return ""
    return (
        f"- certificate: {p['certificate_plants']} plants drawn fresh from the box, each on "
        f"its own noise; deployable = every requirement met on the nominal plant and the "
        f"Clopper-Pearson bound on the violation probability <= {fmt(p['certificate_epsilon'])} "
        f"at confidence {fmt(p['certificate_confidence'])}\n"
    )


def schedule_phrase(p: dict[str, Any]) -> str:
    """How the baselines use the nominal model (section 1)."""
    sched = {"speed": "speed-scheduled", "none": "unscheduled"}
    ff = p.get("pid_feedforward", "none")
    pid = f"PID {sched[p.get('pid_schedule', 'none')]}, feed-forward {ff}"
    fo = f"first-order SMC {sched[p.get('fosmc_schedule', 'none')]}"
    u0 = p.get("design_speed")
    design = f" (gains expressed at the design speed {fmt(u0)} m/s)" if u0 else ""
    return f"baselines: {pid}; {fo}{design}"


def designs_section(d: dict[str, Any]) -> str:
    """Section 2: gains, costs, deployability (the tuning result's verdict), rudder effort."""
    rows = [
        [
            LAW_NAMES[r["controller"]],
            gains_text(r["gains"]),
            fmt(r["cost"]),
            fmt(r["default_cost"]),
            fmt(r["oos_mean"]),
            "**yes**" if r["deployable"] else "no",
            yes(r["in_sample"]["deployable"]),
            yes(r["out_of_sample"]["deployable"]),
            fmt(r["rudder_rate_rms_deg_s"], 3),
            fmt(r["rudder_travel_deg"], 3),
        ]
        for r in d["comparison"]["rows"]
    ]
    heads = ["law", "tuned gains", "J", "J default gains", "J held out (mean)", "deployable"]
    heads += ["requirements met in sample", "held out", "RMS rudder rate deg/s"]
    heads += ["rudder travel deg"]
    return (
        "## 2. The designs (`sosmc compare-laws --profile engineering`)\n\n"
        "J: mean RMSE over the set points and tuning plants, deg. *Deployable* is the "
        f"tuning result's own verdict ({verdict_basis(d['comparison']['rows'])}); beside it, "
        "whether the "
        "requirements hold on every tuning plant and on every held-out case. Rudder "
        "effort: nominal plant, mean over the set points.\n\n"
        + table(heads, rows)
        + "\n\n"
        + needs_table(d["comparison"]["rows"])
        + "\n\n"
        + "Certified or not (the certificate each tuning ends with; `deployable` is the "
        "nominal plant and the certificate together):\n\n"
        + certificate_table(d["comparison"]["rows"])
        + "\n\n"
        + deployability_lines(d["comparison"]["rows"])
    )


def requirement_rows(block_in: dict[str, Any], block_out: dict[str, Any] | None) -> list[list[str]]:
    """One row per requirement: limit, then value / margin / met in and out of sample."""
    outs = block_out["requirements"] if block_out else [None] * len(block_in["requirements"])
    rows = []
    for r, o in zip(block_in["requirements"], outs, strict=True):
        cells = [r["name"], fmt(r["limit"]), fmt(r["value"]), fmt(r["margin"])]
        cells.append("yes" if r["met"] else "**no**")
        if o is None:
            cells += ["-", "-", "-"]
        else:
            cells += [fmt(o["value"]), fmt(o["margin"]), "yes" if o["met"] else "**no**"]
        rows.append(cells)
    return rows


def requirements_section(d: dict[str, Any]) -> str:
    """Section 3: each law's requirement table with margins, in and out of sample."""
    heads = ["requirement", "limit", "value", "margin", "met"]
    heads += ["value held out", "margin held out", "met held out"]
    parts = ["## 3. Requirements (worst over set points x plants; margin = limit - value)\n"]
    for law, rep in d["tunes"].items():
        rows = requirement_rows(rep["in_sample"], rep.get("out_of_sample"))
        parts.append(f"### {LAW_NAMES[law]}\n\n" + table(heads, rows) + "\n")
        held_out = rep.get("out_of_sample")
        where, block = ("held out", held_out) if held_out else ("in sample", rep["in_sample"])
        parts += [f"- not met {where}: {x}" for x in block["deployable_reasons"]]
        parts.append("")
    return "\n".join(parts)


def figures_section(d: dict[str, Any]) -> str:
    """Section 4: step responses (nominal plant, rate-limited rudder)."""
    parts = ["## 4. Step responses (nominal plant, rate-limited rudder)\n"]
    parts += [f"![{LAW_NAMES[law]}]({path})\n" for law, path in d["figures"].items()]
    return "\n".join(parts)


def pareto_section(d: dict[str, Any]) -> str:
    """Section 5: the trade-off curve, or a note why it is missing."""
    head = "## 5. Trade-off curve: RMSE against rudder effort (super-twisting)\n\n"
    pts = (d.get("pareto") or {}).get("points")
    if not pts:
        return head + f"The trade-off curve is {d['pareto_note']}\n"
    chosen = [pts[i] for i in d["pareto"]["non_dominated"]]
    if not chosen:
        note = d["pareto"].get("note") or "no point of the sweep met the requirements"
        return head + f"No trade-off curve: {note}.\n"
    chosen = sorted(chosen, key=lambda p: p["effort"])
    rows = [
        [fmt(p["cost"]), fmt(p["effort"]), p.get("kind", "-"), gains_text(p.get("gains", {}))]
        for p in chosen
    ]
    heads = ["J (mean RMSE, deg)", "RMS rudder rate, deg/s", "found by run", "gains"]
    figure = d["pareto"].get("figure")
    image = f"![trade-off curve]({figure})\n\n" if figure else ""
    intro = f"`sosmc {d['pareto_note']}`; non-dominated designs meeting every requirement:\n\n"
    return head + image + intro + table(heads, rows) + "\n"


def robustness_section(d: dict[str, Any]) -> str:
    """Section 6: the held-out (out-of-sample) block of each law."""
    rows = []
    for law, rep in d["tunes"].items():
        o = rep.get("out_of_sample")
        if o is None:
            rows.append([LAW_NAMES[law], fmt(rep["cost"])] + ["-"] * 5)
            continue
        scores = [fmt(o[k]) for k in ("mean", "worst", "cvar")]
        share = fmt(100.0 * o["diverged_share"], 3)
        rows.append([LAW_NAMES[law], fmt(rep["cost"]), *scores, share, fmt(o["default"]["mean"])])
    heads = ["law", "J in sample", "J held out mean", "worst", "CVaR", "diverged %"]
    return (
        "## 6. Held-out robustness (fresh noise seeds x fresh plants)\n\n"
        + table([*heads, "default gains, mean"], rows)
        + "\n"
    )


def paper_verdict(pap: dict[str, Any]) -> str:
    """The paper profile's verdict in two sentences, from its ``tune --json`` dict."""
    gain = 100.0 * (1.0 - pap["cost"] / pap["default_cost"])
    oos = pap.get("out_of_sample")
    held = ""
    if oos:
        held = f" (held out: {fmt(100.0 * (1.0 - oos['cost'] / oos['default']['cost']), 2)} %)"
    why = pap["deployable_reasons"]
    status = "deployable" if pap["deployable"] else "not deployable"
    if why:
        status += f" ({len(why)} requirements fail, among them {why[0]})"
    rate = next(r for r in pap["requirements"] if r["name"] == "rudder_rate_rms_deg_s")
    return (
        f"On the `paper` profile {pap['optimizer'].upper()} lowers J of the super-twisting "
        f"law by {fmt(gain, 2)} % against the default gains{held}, and that is the whole "
        f"verdict: the requirements are only reported, and the design is {status}; its "
        f"worst RMS rudder rate is {fmt(rate['value'], 3)} deg/s."
    )


def engineering_verdict(rows: list[dict[str, Any]], basis: str) -> str:
    """The engineering verdict from the ``compare-laws`` rows: the tuning results' own
    ``deployable`` first (``basis`` says what it rests on), then held-out J."""
    ok = [r for r in rows if r["deployable"]]
    if ok:  # the lowest held-out J among the deployable designs
        best = min(ok, key=lambda r: r["oos_mean"])
    else:  # the least violated: the largest smallest relative margin held out
        best = max(rows, key=lambda r: np.nan_to_num(r["out_of_sample"]["min_margin"], nan=-np.inf))
    names = ", ".join(LAW_NAMES[r["controller"]] for r in ok)
    if len(ok) == 1:
        who = "only one law is, and it"
    elif ok:
        who = f"{names} are, and the best of them"
    else:
        who = "no law is in this run; the closest"
    m = best["out_of_sample"]
    text = (
        "On the `engineering` profile, with every law given the same nominal model, the "
        f"question becomes which law is deployable ({basis}): {who} is "
        f"{LAW_NAMES[best['controller']]} (held-out J {fmt(best['oos_mean'])}, binding "
        f"requirement held out {m['binding'] or 'none'}, relative margin "
        f"{fmt(100.0 * m['min_margin'], 3)} %)."
    )
    sosmc = next((r for r in rows if r["controller"] == "sosmc"), None)
    if sosmc is not None:
        cost = 100.0 * (sosmc["cost"] / sosmc["default_cost"] - 1.0)
        text += (
            " The super-twisting design there moves its rudder at "
            f"{fmt(sosmc['rudder_rate_rms_deg_s'], 3)} deg/s RMS on the nominal plant, and its "
            f"J is {fmt(abs(cost), 2)} % {'higher' if cost > 0 else 'lower'} than that of the "
            "default gains: the requirements, not J, decide the design."
        )
    return text + (
        " The engineering verdict ranks designs by deployability first and J second; the "
        "paper's ranks them by J alone."
    )


def verdict_paragraph(d: dict[str, Any]) -> str:
    """Section 7: how the paper profile's verdict and the engineering verdict differ."""
    rows = d["comparison"]["rows"]
    text = paper_verdict(d["paper"]) + " " + engineering_verdict(rows, verdict_basis(rows))
    return "## 7. Paper verdict and engineering verdict\n\n" + text + "\n"


def ablation(d: dict[str, Any]) -> str:
    """Section 8: the baselines with and without the nominal model."""
    return ablation_section(d.get("ablation") or [])


def build_markdown(d: dict[str, Any]) -> str:
    """The whole document from the dict :func:`collect` returns."""
    head = "# Engineering design of the heading controllers (REMUS 100)\n\n"
    head += "Generated by `experiments/design_report.py`; do not edit by hand"
    head += f" (run time {fmt(d['elapsed_s'], 3)} s).\n\n"
    sections = [problem_section, designs_section, requirements_section, figures_section]
    sections += [pareto_section, robustness_section, verdict_paragraph, ablation]
    return head + "\n".join(s(d) for s in sections)


def main(argv: list[str] | None = None) -> None:
    """Collect, build and write the document."""
    args = parse_args(argv)
    if args.from_data:
        data = json.loads(args.from_data.read_text(encoding="utf-8"))
    else:
        data = collect(args)
        if args.save_data:
            args.save_data.write_text(json.dumps(data, indent=1), encoding="utf-8")
    text = build_markdown(data)
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
