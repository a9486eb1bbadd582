"""Every speed goal of docs/performance.md, measured side by side in one run.

Usage::

    python experiments/bench_commands.py [--repeats 3] [--bound ../shared/bench/limit_simd.c]
        [--only NAME ...] [--out results.json] [--docs docs/performance.md] [--json]
    python experiments/bench_commands.py --from results.json --docs docs/performance.md

Each measurement runs ``sosmc`` as a fresh process from a temporary folder (its
run folders land there) with the kernel cache of the environment and Python's
bytecode cache, as a user's install has them (both warmed by a first, untimed
``simulate``; ``PYTHONDONTWRITEBYTECODE`` is dropped from the commands'
environment, else an editable install recompiles every module of the package
in every command). The machine may be shared: the load average and
the CPU (``lscpu``'s model name) go with the figures, and every goal that is a
ratio is measured against a figure of the same run. Measurements (``--only``):

* ``kernel``: ``sosmc bench --json --bound B`` for ``native``, ``avx2`` and
  ``avx512`` (a target the CPU lacks is built, not run);
* ``simulate``: ``sosmc simulate --json`` (defaults, PNG included), <= 1.5 s;
* ``tune_paper``: ``sosmc tune --json``, wall <= 1.3 x ``elapsed_s`` + 0.5 s;
* ``tune_engineering``: ``sosmc tune --profile engineering --json``, wall <= 1.3 x
  floor + 1 s, the floor being every candidate-step the command simulates
  (:func:`engineering_work`: the FEs, the screening of the restarts, the scores
  and the certificate) over the two-thread speed of the same kernel on a batch
  of the tune's shape, timed just before;
* ``certify``: ``sosmc certify --profile engineering`` of the configured gains on
  90 and on 700 plants, <= 3 s;
* ``compare_model``: ``sosmc compare-model`` of a vehicle (``--vehicle``, default
  the configured plant written as a vehicle file) on every shared trial, <= 3 s;
* ``logging``: ``sosmc bench --logging --json`` (1 M samples), write <= 2.5 s;
* ``campaign``: ``sosmc campaign --seeds S`` (a measured subset), scaled to the
  full campaign's tasks, <= 6 min.

``--out FILE`` is written after every measurement. ``--docs FILE`` rewrites the
goals table of FILE between its markers (:mod:`bench_table`) from the results;
``--from FILE`` starts from a saved ``--out`` file (with ``--only``: those
measured again and merged in).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from bench_table import rewrite_docs

from toolbox.profiles import load_profile
from toolbox.tuning.run import make_objective

ROOT = Path(__file__).resolve().parents[1]
BOUND = ROOT.parent / "shared" / "bench" / "limit_simd.c"
TRIALS = ROOT.parent / "shared" / "data" / "trials"
MEASUREMENTS = (
    "kernel", "simulate", "tune_paper", "tune_engineering", "certify", "compare_model",
    "logging", "campaign", "ci",
)  # fmt: skip
#: Measurements that run only when named in ``--only``.
OPT_IN = ("ci",)


@dataclass(frozen=True)
class Run:
    """One command: wall time, CPU time (user + system of it and its children), JSON."""

    wall: float
    cpu: float
    rep: dict[str, Any]


def command(args: list[str], cwd: str) -> Run:
    """``sosmc <args>`` in a fresh process: its times and JSON output."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "toolbox", *args], capture_output=True, text=True, cwd=cwd, env=env
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    if proc.returncode != 0:
        raise SystemExit(f"sosmc {' '.join(args)} failed: {proc.stderr.strip()[-300:]}")
    return Run(wall, cpu, json.loads(proc.stdout))


def cpu_name() -> str:
    """``lscpu``'s model name (or the platform's processor string)."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        import platform

        return platform.processor() or platform.machine()
    names = [line.split(":", 1)[1].strip() for line in out.splitlines() if "Model name" in line]
    return names[0] if names else "unknown"


def _now() -> str:
    return time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())


def load() -> float:
    """The 1-minute load average."""
    return os.getloadavg()[0]


def kernel(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """``sosmc bench --json`` for each target, with the bound when it exists."""
    out: dict[str, Any] = {}
    for target in ("native", "avx2", "avx512"):
        extra = ["--bound", str(args.bound.resolve())] if args.bound.exists() else []  # cwd: tmp
        cmd = ["bench", "--json", "--repeats", "5", "--target", target, *extra]
        out[target] = command(cmd, tmp).rep
    return out


def simulate(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """Wall times of ``sosmc simulate --json`` (defaults)."""
    runs = [command(["simulate", "--json"], tmp) for _ in range(args.repeats)]
    return {"wall_s": [r.wall for r in runs], "cpu_s": [r.cpu for r in runs], "load": load()}


def tune_paper(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """Wall times of ``sosmc tune --json`` against their own optimisation."""
    runs = []
    for _ in range(args.repeats):
        r = command(["tune", "--json"], tmp)
        runs.append(
            {"wall_s": r.wall, "cpu_s": r.cpu, "elapsed_s": r.rep["elapsed_s"], "load": load()}
        )
    return {"runs": runs}


def _timed(fn: Callable[[], Any]) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def tune_kernel_speed(cfg: Any, repeats: int) -> float:
    """Two-thread candidate-steps/s of the tune's kernel on one batch of its shape
    (a population on every case and scenario: one kernel call)."""
    objective = make_objective(cfg)
    lo, hi = objective.space.bounds[:, 0], objective.space.bounds[:, 1]
    unit = np.random.default_rng(0).random((cfg.tuning.population, len(lo)))
    gains = objective.space.to_gains(lo + unit * (hi - lo))
    objective.results(gains)  # build or load, warm up
    work = len(gains) * objective.steps_per_evaluation
    return work / min(_timed(lambda: objective.results(gains)) for _ in range(max(3, repeats)))


def engineering_work(cfg: Any, rep: dict[str, Any]) -> dict[str, int]:
    """Candidate-steps of one ``tune --profile engineering`` run, by part.

    Per plant case ``P`` steps (every scenario once). ``optimisation``: the FEs
    (``candidate_steps``); ``screening``: each restart's winner on the pool and on
    the tuning members; ``scores``: the winner's check, the in-sample and nominal
    scores (winner and default gains) and the held-out scores (2 rows x seeds x
    plants); ``certificate``: its nominal plant and its fresh plants.
    """
    objective = make_objective(cfg)
    r = cfg.robust
    cases = max(1, r.members) * (r.realisations if not r.members else 1)
    per_case = objective.steps_per_evaluation // cases
    screen = r.screen_restarts * (r.screen_members + r.members) if r.screen_members else 0
    held_out = 2 * r.oos_noise_seeds * max(1, r.oos_members)
    scores = 1 + 1 + 2 * cases + 2 + held_out
    cert = rep.get("certificate") or {}
    plants = int(cert.get("plants", 0))
    return {
        "optimisation": int(rep["candidate_steps"]),
        "screening": screen * per_case,
        "scores": scores * per_case,
        "certificate": (1 + plants) * per_case if cert else 0,
    }


def tune_engineering(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """``sosmc tune --profile engineering --json`` against its compute floor."""
    cfg = load_profile("engineering")
    speed = tune_kernel_speed(cfg, args.repeats)
    run = command(["tune", "--profile", "engineering", "--json"], tmp)
    wall, rep = run.wall, run.rep
    if args.reports:  # the whole output, e.g. for experiments/regression.py
        (args.reports / "tune_engineering.json").write_text(json.dumps(rep, indent=1) + "\n")
    work = engineering_work(cfg, rep)
    floor = sum(work.values()) / speed
    cert = rep.get("certificate") or {}
    return {
        "wall_s": wall,
        "cpu_s": run.cpu,
        "elapsed_s": rep["elapsed_s"],
        "candidate_steps": rep["candidate_steps"],
        "work": work,
        "kernel_two_thread_candidate_steps_per_s": speed,
        "floor_s": floor,
        "limit_s": 1.3 * floor + 1.0,
        "certificate_s": cert.get("elapsed_s"),
        "budget": rep.get("budget"),
        "gains": rep["best"],
        "load": load(),
    }


def certify(args: argparse.Namespace, tmp: str, gains: dict[str, float] | None) -> dict[str, Any]:
    """``sosmc certify --profile engineering`` of ``gains`` (default: the configured
    ones) on 90 (``--plants 0``: the binomial minimum) and the profile's 700 plants."""
    cfg = load_profile("engineering")
    if gains is None:
        g = cfg.controller.sosmc
        gains = {"lam": g.lam, "mu1": g.mu1, "mu2": g.mu2, "wt": g.wt}
    text = ",".join(repr(float(gains[k])) for k in ("lam", "mu1", "mu2", "wt"))
    out: dict[str, Any] = {"gains": gains}
    for plants in (0, cfg.certificate.plants):
        runs = []
        for _ in range(args.repeats):
            cmd = ["certify", "--profile", "engineering", "--gains", text, "--json"]
            r = command([*cmd, "--plants", str(plants), "--no-record"], tmp)
            runs.append(
                {"wall_s": r.wall, "cpu_s": r.cpu, "elapsed_s": r.rep["elapsed_s"], "load": load()}
            )
        out[f"plants_{plants or 90}"] = runs
    return out


def write_vehicle(folder: str) -> Path:
    """The configured plant as a vehicle file (what ``compare-model`` reads)."""
    from toolbox.config import Config
    from toolbox.identification.vehicle import VehicleModel
    from toolbox.plant.coefficients import load_coefficients

    p = Config().plant
    vehicle = VehicleModel(
        coefficients=load_coefficients(p.coefficients),
        rudder_time_constant=p.rudder_time_constant,
        rudder_rate_max=float("inf"),
        rudder_max=float(np.radians(p.rudder_max_deg)),
        speed_range=(1.0, 2.0),
        structure="full",
        servo_box={"T_delta": (p.rudder_time_constant, p.rudder_time_constant)},
    )
    return vehicle.save(Path(folder) / "vehicle.toml")


def compare_model(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """``sosmc compare-model`` on every shared trial (bags), without and with PNGs."""
    trials = sorted(str(p) for p in args.trials.iterdir() if p.is_dir())
    vehicle = str(args.vehicle or write_vehicle(tmp))
    out: dict[str, Any] = {"trials": len(trials)}
    command(["compare-model", vehicle, *trials, "--no-plots", "--json"], tmp)  # decode cache
    for key, extra in (("no_plots", ["--no-plots"]), ("plots", [])):
        runs = [
            command(["compare-model", vehicle, *trials, *extra, "--json"], tmp)
            for _ in range(args.repeats)
        ]
        out[key] = {"wall_s": [r.wall for r in runs], "cpu_s": [r.cpu for r in runs],
                    "load": load()}  # fmt: skip
    return out


def logging(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """``sosmc bench --logging --json`` (1 M samples of 8 fields)."""
    rep = command(["bench", "--logging", "--json", "--repeats", str(args.repeats)], tmp).rep
    return {**rep, "load": load()}


def campaign(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """A campaign of ``--campaign-seeds`` seeds S (every optimizer, space, draw and case
    of the full one), scaled to the full campaign's 30 seeds: its wall time plus the
    tuning of the 30 - S further seeds, at the measured tuning time per seed over the
    two workers (``task_s``, the sum of the tuning tasks' own times, / 2)."""
    seeds = args.campaign_seeds
    out_dir = str(Path(tmp) / f"campaign-{seeds}")
    run = command(["campaign", "--seeds", str(seeds), "--out", out_dir, "--json"], tmp)
    wall, rep = run.wall, run.rep
    per_seed = rep["task_s"] / 2 / seeds
    return {
        "seeds": seeds,
        "wall_s": wall,
        "cpu_s": run.cpu,
        "campaign_wall_s": rep["wall_s"],
        "task_s": rep["task_s"],
        "tasks": rep["tasks"],
        "full_estimate_s": wall + (30 - seeds) * per_seed,
        "load": load(),
    }


def ci(args: argparse.Namespace, tmp: str) -> dict[str, Any]:
    """``.ci/run`` (fresh virtual environment, install, tests) in a fresh clone of HEAD."""
    clone = Path(tmp) / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    t0 = time.perf_counter()
    proc = subprocess.run(["bash", ".ci/run"], cwd=clone, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    tail = proc.stdout.strip().splitlines()[-1:] if proc.stdout.strip() else []
    return {"wall_s": wall, "returncode": proc.returncode, "summary": tail, "load": load()}


def measure(args: argparse.Namespace, out: dict[str, Any]) -> dict[str, Any]:
    """Every selected measurement, in the order of :data:`MEASUREMENTS`, added to
    ``out`` (written to ``--out`` after each one)."""
    out.setdefault("date", _now())
    out.setdefault("load_before", load())
    out["cpu"] = cpu_name()
    with tempfile.TemporaryDirectory() as tmp:
        command(["simulate", "--json"], tmp)  # warm the kernel cache
        for name in MEASUREMENTS:
            if (name not in args.only) if args.only else name in OPT_IN:
                continue
            print(f"[{time.strftime('%H:%M:%S')}] {name} (load {load():.1f})", file=sys.stderr)
            if name == "certify":  # the tuned design when the tune ran
                out[name] = certify(args, tmp, out.get("tune_engineering", {}).get("gains"))
            else:
                out[name] = RUNS[name](args, tmp)
            out["load_after"], out["date_end"] = load(), _now()
            if args.out:
                args.out.write_text(json.dumps(out, indent=1) + "\n")
    return out


RUNS: dict[str, Callable[[argparse.Namespace, str], dict[str, Any]]] = {
    "kernel": kernel,
    "simulate": simulate,
    "tune_paper": tune_paper,
    "tune_engineering": tune_engineering,
    "compare_model": compare_model,
    "logging": logging,
    "campaign": campaign,
    "ci": ci,
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--bound", type=Path, default=BOUND)
    parser.add_argument("--trials", type=Path, default=TRIALS)
    parser.add_argument("--vehicle", type=Path, default=None)
    parser.add_argument("--campaign-seeds", type=int, default=2)
    parser.add_argument("--only", nargs="+", choices=MEASUREMENTS, default=None)
    parser.add_argument("--from", dest="source", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--docs", type=Path, default=None)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--reports", type=Path, default=None, help="folder for whole outputs")
    args = parser.parse_args()
    res = json.loads(args.source.read_text()) if args.source else {}
    if not args.source or args.only:  # --from with --only: measure those again, merged
        res = measure(args, res)
    if args.docs:
        rewrite_docs(args.docs, res)
    if args.json:
        print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
