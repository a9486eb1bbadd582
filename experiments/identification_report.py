"""The identification workflow end to end, with the figures and numbers of docs/identification.md.

Part 1, the shared trials (``../shared/data/trials`` beside the checkout, or
``--trials DIR``): identify on the zig-zags and turning circles (A01-A09), write
the vehicle file, replay the pull-out, multisine and autopilot trials
(A10-A12, never seen by the fit or the structure choice) through it::

    python experiments/identification_report.py shared --out results/

Part 2, where the truth is known: noisy manoeuvres of one of the toolbox's own
plants (``--plant``, default the open-loop stable ``nomoto_stable``), identified
for ``--seeds`` noise seeds, and the share of the 95 % intervals that cover the
true coefficients::

    python experiments/identification_report.py coverage --seeds 10 --out results/

Each part writes ``<out>/identification_<part>.json`` and its PNGs into
``docs/figures/`` (``--figures DIR``), and prints the timings with the CPU.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIT = [
    "A01_zigzag10_U1.0", "A02_zigzag10_U1.5", "A03_zigzag10_U2.0", "A04_zigzag20_U1.0",
    "A05_zigzag20_U1.5", "A06_zigzag20_U2.0", "A07_turn+15_U1.0", "A08_turn+15_U1.5",
    "A09_turn+15_U2.0",
]  # fmt: skip
TEST = ["A10_pullout10_U1.5", "A11_multisine_U1.5", "A12_autopilot_U1.5"]
#: Trial sets of the truth-known check: (manoeuvre, rudder deg, speed m/s, duration s).
DESIGNS: dict[str, list[tuple[str, float, float, float]]] = {
    # four short trials (zig-zag 20/20 at three speeds, a turn)
    "short": [("zigzag", 20.0, 1.0, 40.0), ("zigzag", 20.0, 1.5, 40.0),
              ("zigzag", 20.0, 2.0, 40.0), ("turn", 15.0, 1.5, 30.0)],
    # the shared trials' fit set: zig-zags 10/10 and 20/20 (120 s), turns (90 s), 3 speeds
    "shared": [(k, a, u, d) for k, a, d in (("zigzag", 10.0, 120.0), ("zigzag", 20.0, 120.0),
               ("turn", 15.0, 90.0)) for u in (1.0, 1.5, 2.0)],
}  # fmt: skip


def cpu() -> str:
    """The CPU model (lscpu), for the timings."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in out.splitlines():
            if line.startswith("Model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def shared(args: argparse.Namespace) -> dict[str, Any]:
    """Part 1 (module docstring)."""
    from toolbox.identification.compare import compare_model, draw_comparison
    from toolbox.identification.identify import identify
    from toolbox.identification.vehicle import load_vehicle
    from toolbox.trials import load_trials

    trials_dir = Path(args.trials)
    t0 = time.perf_counter()
    fit_trials = load_trials([trials_dir / n for n in FIT])
    t_load = time.perf_counter() - t0
    result = identify(fit_trials)
    report = result.to_dict()
    vehicle_path = Path(args.out) / "shared_A_vehicle.toml"
    vehicle_path.unlink(missing_ok=True)
    result.vehicle("shared_A").save(vehicle_path)
    vehicle = load_vehicle(vehicle_path)
    test_trials = load_trials([trials_dir / n for n in TEST])
    t1 = time.perf_counter()
    cmp = compare_model(vehicle, test_trials)
    t_cmp = time.perf_counter() - t1
    figures = Path(args.figures)
    pngs = draw_comparison(cmp, figures / "identification_test")
    candidates_png = draw_candidates(report, figures / "identification_candidates.png")
    return {
        "cpu": cpu(),
        "load_s": t_load,
        "identify": report,
        "vehicle": str(vehicle_path),
        "compare": cmp.to_dict() | {"plots": pngs},
        "compare_s": t_cmp,
        "figures": [*pngs.values(), candidates_png],
    }


def draw_candidates(report: dict[str, Any], path: Path) -> str:
    """Held-out cost of each candidate structure (bar chart, log scale)."""
    from matplotlib.figure import Figure

    cands = report["candidates"]
    if not cands:
        return ""
    fig = Figure(figsize=(7, 3), layout="constrained")
    ax = fig.subplots()
    names = [c["structure"] for c in cands]
    costs = [c["held_out_cost"] for c in cands]
    colors = ["C1" if n == report["structure"] else "C0" for n in names]
    ax.bar(names, costs, color=colors)
    ax.set_yscale("log")
    ax.set_ylabel("held-out cost per residual")
    ax.set_title("candidate structures, cross-validated (chosen in orange)", fontsize=9)
    ax.tick_params(axis="x", labelsize=7)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return str(path)


def coverage(args: argparse.Namespace) -> dict[str, Any]:
    """Part 2 (module docstring): one of the toolbox's plants identified over noise seeds."""
    import pandas as pd

    from toolbox.identification.family import normalised_from_coefficients
    from toolbox.identification.identify import identify
    from toolbox.identification.settings import IdentificationSettings
    from toolbox.plant.coefficients import load_coefficients
    from toolbox.plant.model import SwayYawModel
    from toolbox.trials.manoeuvres import Manoeuvre, run_manoeuvre
    from toolbox.trials.record import noise_rng
    from toolbox.trials.trial import Trial

    coef = load_coefficients(args.plant)
    specs = DESIGNS[args.design]
    if args.long:
        specs = [(k, a, u, 1.5 * d) for k, a, u, d in specs] + [("zigzag", 10.0, 1.5, 60.0)]
    runs = []
    for kind, a, speed, duration in specs:
        m = Manoeuvre(kind, rudder_deg=a, heading_change_deg=a, duration_s=duration)
        runs.append(run_manoeuvre(m, SwayYawModel(coef, speed=speed), dt=0.02))
    truth = normalised_from_coefficients(coef) | {"T_delta": 0.1}
    # The plant runs at a constant speed: the measured speed, an input whose noise the
    # cost does not model, is each trial's mean (docs/identification.md, section 6).
    settings = IdentificationSettings(
        structures=("prestero",), hold="start", rate_limit="off", speed_window=math.inf
    )
    rows, seconds = [], []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        trials = []
        for i, run in enumerate(runs):
            meas = run.measured(noise_rng(seed, f"{run.manoeuvre.name}-{i}"))
            cols = {"t": run.columns["t"], **meas, "delta_cmd": run.columns["delta_cmd"]}
            trials.append(Trial(f"{run.manoeuvre.name}@{run.speed}", pd.DataFrame(cols), {}))
        t0 = time.process_time()
        est = identify(trials, settings).estimates
        seconds.append(time.process_time() - t0)
        oracle = linear_oracle(trials, runs, truth, est.names)
        undetermined = est.undetermined()
        for n, v, sd in zip(est.names, est.values, est.sd, strict=True):
            lo, hi = est.interval(n)
            w_lo, w_hi = est.wald_interval(n)
            rows.append({"seed": seed, "name": n, "estimate": float(v), "sd": float(sd),
                         "truth": truth[n], "interval": [lo, hi],
                         "covered": bool(lo <= truth[n] <= hi),
                         "wald_covered": bool(w_lo <= truth[n] <= w_hi),
                         "flagged": n in undetermined, "oracle_z": oracle[n],
                         "oracle_covered": abs(oracle[n]) <= est.z})  # fmt: skip
        last = rows[-len(est.names) :]
        print(
            f"seed {seed}: {sum(r['covered'] for r in last)}/{len(est.names)} "
            f"(Wald: {sum(r['wald_covered'] for r in last)}, "
            f"perfect: {sum(r['oracle_covered'] for r in last)}; {seconds[-1]:.1f} s)",
            flush=True,
        )
    identifiable = [r for r in rows if not r["flagged"]]
    return {
        "cpu": cpu(),
        "seeds": args.seeds,
        "trials": [f"{k} {a:g} deg at {u:g} m/s, {d:g} s" for k, a, u, d in specs],
        "coverage_all": float(np.mean([r["covered"] for r in rows])),
        "coverage_identifiable": float(np.mean([r["covered"] for r in identifiable])),
        "wald_coverage_identifiable": float(np.mean([r["wald_covered"] for r in identifiable])),
        "oracle_coverage_all": float(np.mean([r["oracle_covered"] for r in rows])),
        "oracle_coverage_identifiable": float(np.mean([r["oracle_covered"] for r in identifiable])),
        "identifiable_count": len(identifiable),
        "per_parameter": {
            n: float(np.mean([r["covered"] for r in rows if r["name"] == n]))
            for n in dict.fromkeys(r["name"] for r in rows)
        },
        "cpu_seconds_per_identification": float(np.median(seconds)),
        "rows": rows,
    }


def linear_oracle(
    trials: list[Any], runs: list[Any], truth: dict[str, float], names: tuple[str, ...]
) -> dict[str, float]:
    """Per parameter, the error in sd of the linearised estimate from the truth, with the
    true speeds and noise sigmas (:func:`~toolbox.identification.fit.linearised_step`):
    exactly standard normal, so its coverage is that of a perfect interval on these draws."""
    from toolbox.identification.data import prepare
    from toolbox.identification.family import NO_RATE_LIMIT
    from toolbox.identification.fit import linearised_step
    from toolbox.trials.trial import Trial

    data = []
    for trial, run in zip(trials, runs, strict=True):
        frame = trial.frame.copy()
        frame["u"] = run.speed
        data.append(prepare(Trial(trial.name, frame, {}), math.radians(15.0), "start", math.inf))
    noise = runs[0].manoeuvre.noise.sigmas()
    sigma = np.array([noise["v"], noise["r"], noise["psi"], noise["delta"]])
    x0 = np.array([[run.columns[c][0] for c in ("v", "r", "psi", "delta")] for run in runs])
    got, step, sd = linearised_step(
        data, names, truth | {"rate_max": NO_RATE_LIMIT}, sigma, (True, True, False, True), x0
    )
    return {n: float(x / s) for n, x, s in zip(got, step, sd, strict=True)}


def main() -> None:
    """Command line (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("part", choices=("shared", "coverage"))
    p.add_argument("--trials", default=str(ROOT.parent / "shared" / "data" / "trials"))
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--first-seed", type=int, default=0)
    p.add_argument("--plant", default="nomoto_stable", help="coefficient set of the truth")
    p.add_argument("--long", action="store_true", help="longer trials and a 10/10 zig-zag")
    p.add_argument("--design", choices=tuple(DESIGNS), default="short", help="trial set")
    p.add_argument("--out", default="results")
    p.add_argument("--figures", default=str(ROOT / "docs" / "figures"))
    args = p.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    out = shared(args) if args.part == "shared" else coverage(args)
    out["wall_s"] = time.perf_counter() - t0
    size = ("_long" if args.long else "") + ("" if args.design == "short" else f"_{args.design}")
    suffix = f"_{args.plant}{size}_{args.first_seed}" if args.part == "coverage" else ""
    path = Path(args.out) / f"identification_{args.part}{suffix}.json"
    path.write_text(json.dumps(out, indent=1, default=lambda x: None if x != x else str(x)))
    print(f"{args.part}: {out['wall_s']:.1f} s on {out['cpu']}; written {path}")
    if args.part == "coverage":
        print(
            f"coverage {out['coverage_identifiable']:.3f} of {out['identifiable_count']} "
            f"(Wald {out['wald_coverage_identifiable']:.3f}; a perfect interval's on these "
            f"draws: {out['oracle_coverage_identifiable']:.3f}); "
            f"all {out['coverage_all']:.3f}, perfect {out['oracle_coverage_all']:.3f}"
        )
    else:
        for name, fits in out["compare"]["fits"].items():
            print(name, {s: round(f["fit_percent"], 1) for s, f in fits.items()})


if __name__ == "__main__":
    main()
