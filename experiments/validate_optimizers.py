"""Validate the optimizers on standard functions and write ``docs/optimizers.md``.

Every optimizer of :mod:`toolbox.optim` (and the random-search baseline) runs with its
default settings on Sphere, Rosenbrock, Rastrigin, Ackley and Griewank at D = 2, 10, 30,
30 seeds each, with a budget of ``budget_per_dim * D`` function evaluations. The script
then writes the whole of ``docs/optimizers.md`` (tables, the random-search check, FE
accounting, settings, and the readings each implementation takes); never edit it by hand.

Usage::

    python experiments/validate_optimizers.py [--seeds 30] [--budget-per-dim 3000]
                                              [--dims 2 10 30] [--processes 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from collections.abc import Sequence
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

from toolbox.optim import BASELINES, NONFINITE_PENALTY, OPTIMIZERS, Optimizer, make_optimizer
from toolbox.optim.bee_colony import abc_fitness
from toolbox.optim.feasibility import CV_FLOOR, F_CAP, K, selection_key
from toolbox.optim.functions import FUNCTIONS
from toolbox.optim.result import History, IterationInfo, OptimizeResult

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "optimizers.md"
NAMES = [*OPTIMIZERS, *BASELINES]
#: An optimizer beats random search "widely" on a (function, D) cell when its median final
#: cost is at most MARGIN times random search's and a one-sided Mann-Whitney U test over
#: the seeds gives p < ALPHA.
MARGIN, ALPHA = 0.1, 1e-3

#: Settings tried, on fewer seeds, in every cell where an optimizer misses the margin
#: (besides half and twice its default population), to tell a bug from a weak method.
VARIANTS: dict[str, tuple[dict[str, float], ...]] = {
    "sar": ({"se": 0.2}, {"mu_per_dim": 10.0}),
    "ga": ({"eta_crossover": 5.0}, {"eta_mutation": 5.0}),
    "ff": ({"gamma": 0.1}, {"gamma": 3.0}, {"alpha0": 0.2}, {"alpha0": 1.0}, {"alpha_decay": 0.97}),
    "gwo": ({"a_start": 3.0},),
    "abc": ({"limit": 100},),
    "gso": ({"scrounger_fraction": 0.5},),
}
SWEEP_SEEDS = 10

#: optimizer, its non-default settings (sorted items), function, D, seed, budget
Task = tuple[str, tuple[tuple[str, float], ...], str, int, int, int]


def run_one(task: Task) -> tuple[Task, float, float]:
    """One run: final best cost and CPU time (s) of the run."""
    name, params, fname, dim, seed, budget = task
    tf = FUNCTIONS[fname]
    rng = np.random.default_rng([seed, dim, list(FUNCTIONS).index(fname)])
    start = time.process_time()
    res = make_optimizer(name, **dict(params)).minimize(tf.fun, tf.bounds(dim), budget, rng)
    return task, res.cost, time.process_time() - start


def run_all(tasks: list[Task], processes: int) -> dict[Task, tuple[float, float]]:
    """All runs, spread over ``processes`` worker processes."""
    with Pool(processes) as pool:
        done = pool.imap_unordered(run_one, tasks, chunksize=4)
        return {task: (cost, sec) for task, cost, sec in done}


def costs_of(results: dict, name: str, fname: str, dim: int, params: tuple = ()) -> np.ndarray:
    """Final costs of one cell, ordered by seed, shape (n_seeds,)."""
    keys = sorted(k for k in results if k[:4] == (name, params, fname, dim))
    return np.array([results[k][0] for k in keys])


def fmt(x: float) -> str:
    """Compact scientific notation."""
    return f"{x:.2e}" if x != 0 else "0"


def spread(c: np.ndarray) -> float:
    """Sample standard deviation (ddof = 1), scaled first so that tiny costs do not underflow."""
    scale = float(np.max(np.abs(c))) or 1.0
    return float(np.std(c / scale, ddof=1)) * scale


def results_table(results: dict, dims: Sequence[int]) -> list[str]:
    """Markdown table: mean (std) of the final best cost per function, D and optimizer."""
    lines = ["| function | D | " + " | ".join(NAMES) + " |", "|---|---|" + "---|" * len(NAMES)]
    for fname in FUNCTIONS:
        for dim in dims:
            cells = []
            for name in NAMES:
                c = costs_of(results, name, fname, dim)
                cells.append(f"{fmt(c.mean())} ({fmt(spread(c))})")
            lines.append(f"| {fname} | {dim} | " + " | ".join(cells) + " |")
    return lines


def compare(c: np.ndarray, ref: np.ndarray) -> tuple[float, float, bool]:
    """Median ratio to random search, one-sided U-test p-value, and whether the margin holds."""
    ratio = float(np.median(c) / np.median(ref))
    p = float(mannwhitneyu(c, ref, alternative="less").pvalue)
    return ratio, p, ratio <= MARGIN and p < ALPHA


def random_check(results: dict, dims: Sequence[int]) -> tuple[list[str], list[tuple]]:
    """Table of median ratios to random search with pass marks, and the failing cells."""
    lines = [
        "| function | D | " + " | ".join(OPTIMIZERS) + " |",
        "|---|---|" + "---|" * len(OPTIMIZERS),
    ]
    failures = []
    for fname in FUNCTIONS:
        for dim in dims:
            ref = costs_of(results, "random", fname, dim)
            cells = []
            for name in OPTIMIZERS:
                ratio, p, ok = compare(costs_of(results, name, fname, dim), ref)
                cells.append(f"{fmt(ratio)}" + ("" if ok else " **FAIL**"))
                if not ok:
                    failures.append((name, fname, dim, ratio, p))
            lines.append(f"| {fname} | {dim} | " + " | ".join(cells) + " |")
    return lines, failures


def sweep_tasks(failures: list[tuple], budget_per_dim: int) -> list[Task]:
    """Runs of the settings in VARIANTS (and half / twice the population) for failing cells."""
    tasks = []
    for name, fname, dim, *_ in failures:
        n = make_optimizer(name).params()["population"]
        lowest = make_optimizer(name).min_population
        variants = [
            *VARIANTS.get(name, ()),
            {"population": max(lowest, n // 2)},
            {"population": 2 * n},
        ]
        tasks += [
            (name, tuple(sorted(v.items())), fname, dim, seed, budget_per_dim * dim)
            for v in variants
            for seed in range(SWEEP_SEEDS)
        ]
    return tasks


def sweep_section(results: dict, failures: list[tuple], sweep: list[Task]) -> list[str]:
    """What other settings give in the failing cells (median over SWEEP_SEEDS seeds)."""
    if not failures:
        return []
    lines = [
        "",
        f"To tell a bug from a weak method, each failing cell was rerun with other "
        f"settings on the first {SWEEP_SEEDS} seeds (the random-search reference uses the "
        "same seeds):",
        "",
        "| optimizer | function | D | settings | median | ratio to random | p |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, fname, dim, *_ in failures:
        ref = costs_of(results, "random", fname, dim)[:SWEEP_SEEDS]
        tried = {t[1] for t in sweep if t[0] == name and t[2:4] == (fname, dim)}
        variants = [(), *sorted(tried)]
        for params in variants:
            c = costs_of(results, name, fname, dim, params)[:SWEEP_SEEDS]
            ratio, p, ok = compare(c, ref)
            label = ", ".join(f"{k} = {v}" for k, v in params) or "defaults"
            lines.append(
                f"| {name} | {fname} | {dim} | {label} | {fmt(float(np.median(c)))} | "
                f"{fmt(ratio)}{'' if ok else ' **FAIL**'} | {p:.1e} |"
            )
    return [
        *lines,
        "",
        "Where no setting moves a cell far below the margin, the shortfall is a "
        "property of the method at this budget, not a slip in one rule: each rule is checked "
        "on its own by `tests/test_optim_rules.py`.",
    ]


def cpu_times(results: dict, name: str, dim: int) -> list[float]:
    """CPU seconds of every default-settings run of ``name`` at dimension ``dim``."""
    return [v[1] for k, v in results.items() if k[:2] == (name, ()) and k[3] == dim]


def timing_table(results: dict, dims: Sequence[int]) -> list[str]:
    """Mean CPU time per run (s) by optimizer and D, averaged over functions and seeds."""
    lines = ["| D | " + " | ".join(NAMES) + " |", "|---|" + "---|" * len(NAMES)]
    for dim in dims:
        cells = [f"{np.mean(cpu_times(results, n, dim)):.3f}" for n in NAMES]
        lines.append(f"| {dim} | " + " | ".join(cells) + " |")
    return lines


def settings_section(dims: Sequence[int], budget_per_dim: int) -> list[str]:
    """Default settings of every optimizer and the values they imply per dimension."""
    lines = []
    for name in NAMES:
        opt: Optimizer = make_optimizer(name)
        params = ", ".join(f"`{k} = {v}`" for k, v in opt.params().items())
        lines.append(f"- **{name}** (`{type(opt).__name__}`): {params}.")
    sar, gso, ff, abc = (make_optimizer(n) for n in ("sar", "gso", "ff", "abc"))
    lines += [
        "",
        f"Values these defaults imply, per dimension D (budget {budget_per_dim} D):",
        "",
        "| D | SAR MU | GA p_m = 1/D | FF alpha decay theta | ABC limit = SN D | GSO a "
        "| GSO theta_max | GSO alpha_max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for dim in dims:
        a, theta, alpha, _ = gso.constants(dim, np.ones(dim))
        decay = ff.decay_factor(budget_per_dim * dim)
        lines.append(
            f"| {dim} | {sar.mu_per_dim * dim:g} | {1 / dim:.4f} | {decay:.5f} | "
            f"{abc.population * dim} | {a} | {theta:.4f} | {alpha:.4f} |"
        )
    lines += [
        "",
        "GSO `l_max` is the norm of the bound range, (high - low) sqrt(D): "
        + ", ".join(f"{f} {t.high - t.low:g} sqrt(D)" for f, t in FUNCTIONS.items())
        + ".",
    ]
    return lines


def interface_section() -> list[str]:
    """Short description of the common interface, field names taken from the dataclasses."""

    def names(cls: type) -> str:
        return ", ".join(f"`{f.name}`" for f in dataclasses.fields(cls))

    return [
        "## Interface",
        "",
        "All optimizers minimise a batch objective `fun(X: (B, D)) -> (B,)` over box bounds "
        "with an exact FE budget: `Optimizer.minimize(fun, bounds, budget, rng, callback=None)`"
        " with `bounds` of shape (D, 2) and a `numpy.random.Generator`; the same seed gives a "
        "bit-identical result. Settings are constructor arguments (`make_optimizer(name, "
        "**settings)` by CLI name). A NaN or infinite cost is replaced by the fixed penalty "
        f"{NONFINITE_PENALTY:g} and never becomes the best while any finite cost exists.",
        "",
        f"- `OptimizeResult`: {names(OptimizeResult)}.",
        f"- `History` (one row per batch): {names(History)}.",
        f"- `IterationInfo` (passed to `callback` after every batch): {names(IterationInfo)}.",
    ]


#: How each algorithm uses the selection key (read from its code): order or values.
KEY_USE: dict[str, str] = {
    "sar": "order only: the initial sort into the search and memory groups, the choice of "
    "each social move's centre (a clue beats the current solution when its key is lower) "
    "and the greedy acceptance of eqs. 23-25; restarts use no cost",
    "ga": "order only: tournaments (lowest key of the entrants) and the (mu + lambda) "
    "elitist survival (stable sort of parents and children by key)",
    "ff": "order only: the swarm is sorted by key and a firefly moves toward every "
    "strictly brighter one (lower key); the attraction `beta0 exp(-gamma r^2)` depends on "
    "the distance alone, so no brightness value enters the arithmetic and the rules hold "
    "exactly",
    "gwo": "order only: the leaders alpha, beta, delta are the three lowest keys of the "
    "pack and the previous leaders (stable sort); the positions average the leaders and "
    "never see a cost",
    "abc": "the greedy choice of employed bees and onlookers and the trial counters "
    "(hence the scouts) use the order; the onlooker roulette uses the values, "
    "`fit = 1 / (1 + key)` (see below)",
    "gso": "order only: the producer is the lowest key, it moves to its best scan only "
    "when that scan's key is lower; scroungers and rangers move without a cost",
    "random": "the run's best point alone (kept by the shared bookkeeping)",
}


def _roulette(costs: Sequence[float], violations: Sequence[float]) -> np.ndarray:
    """ABC's onlooker probabilities of a hive with these costs and violations."""
    f, cv = np.array(costs, dtype=float), np.array(violations, dtype=float)
    fit = abc_fitness(selection_key(f, cv))
    return fit / fit.sum()


def constraints_section() -> list[str]:
    """Deb's feasibility rules, the selection key and how each algorithm uses it."""
    one = abc_fitness(selection_key(np.array([12.0, 12.0]), np.array([0.0, 1e-3])))
    mixed = _roulette([12.0, 12.0, 12.0], [0.0, 1e-3, 1e-3])
    worst = _roulette([1.0, 5.0, 9.0], [2.0, 1.0, 0.5])
    lines = [
        "## Constraints: feasibility rules",
        "",
        "A constrained objective returns `Scored(cost, violation)` "
        "(`toolbox.optim.feasibility`; ask/tell: `run.tell(f, cv)`) with the total violation "
        "`cv >= 0` of every candidate, 0 when it is feasible. `sosmc tune` does so when "
        '`[requirements] mode = "enforce"`: `cv` is the sum over the requirements of '
        "`max(0, value - limit) / limit`, each value the worst over the set points and plants "
        "and each limit less `tuning_margin` (`toolbox/requirements/evaluate.py`). "
        "Candidates are then ordered by Deb's rules (2000): a feasible candidate beats an "
        "infeasible one; of two infeasible ones the smaller `cv` wins; of two feasible ones "
        "the smaller cost.",
        "",
        "The algorithms never see `cv`: they receive, in place of the costs, a selection key "
        f"whose order is that order, `key = min(f, {F_CAP:g})` when `cv = 0` and "
        f"`key = {K:g} max(cv, {CV_FLOOR:g})` otherwise, so every infeasible key is above "
        f"{K * CV_FLOOR:g}; an infinite violation (a requirement that could not be "
        "measured, e.g. a response that never settles), or a non-finite cost with a "
        "constraint, ranks worst. A NaN violation is refused (`ConfigError`: `constraint "
        "violation must be a number >= 0 (0 = feasible, inf = not measured), got NaN for "
        "candidate 0`), like a negative one: no order can place it, and the batch would "
        f"otherwise be booked as infeasible with a best cost of {F_CAP:g}. Ask/tell misuse "
        "is refused in one line too, nothing booked: `tell()` before `ask()` (`sar: tell() "
        "without a pending ask() (call ask() first)`), costs or violations that are not one "
        "real number per candidate. Without a constraint the key is the cost itself, so an "
        "unconstrained run is bit for bit what it was. The shared bookkeeping keeps the best "
        "point by the rules: `OptimizeResult.violation` is its violation (`feasible` when 0), "
        "`violations` those of every kept candidate, and `History.best` the cost of the best "
        "point so far, which can rise (a feasible point of higher cost replaces an "
        "infeasible one; a less violated one can cost more).",
        "",
        "How each algorithm uses the key:",
        "",
        *[f"- **{name}**: {KEY_USE[name]}." for name in NAMES],
        "",
        "ABC's roulette is the one place where key values enter arithmetic. A feasible "
        f"source keeps Karaboga's fitness (cost 12: fit = {one[0]:.3g}); an infeasible one "
        f"weighs about `1 / (K cv)` (cv = 1e-3: fit = {one[1]:.3g}). With one feasible and "
        "two slightly infeasible sources of the same cost the onlookers go to an infeasible "
        f"one with probability {mixed[1:].sum():.2g}; while no source is feasible they visit the "
        "sources in proportion to `1 / cv`, whatever their costs (cv = 2, 1, 0.5: p = "
        + ", ".join(f"{p:.3g}" for p in worst)
        + "). Firefly brightness, the other value-based rule in the literature, enters this "
        "implementation only through the order (above).",
    ]
    return lines


def accounting_and_readings() -> list[str]:
    """FE accounting and the readings of ambiguous points, from the classes themselves."""
    lines = [
        "## Function-evaluation accounting",
        "",
        "Every count includes the initial population and every restart; the last batch is "
        "cut to the budget (only its first `remaining` candidates are evaluated), so each "
        "run uses exactly its budget.",
        "",
    ]
    for name in NAMES:
        lines.append(f"- **{name}**: {make_optimizer(name).fe_accounting}")
    lines += ["", "## Readings of ambiguous points", ""]
    for name in OPTIMIZERS:
        lines.append(f"### {name}")
        lines.append("")
        lines += [f"- {text}" for text in make_optimizer(name).readings]
        lines.append("")
    return lines


def write_doc(results: dict, args: argparse.Namespace, wall: float, sweep: list[Task]) -> None:
    """Write ``docs/optimizers.md`` from the results."""
    dims = args.dims
    check, failures = random_check(results, dims)
    verdict = (
        ["Every optimizer beats random search widely in every cell."]
        if not failures
        else ["Cells where an optimizer does **not** beat random search widely:", ""]
        + [
            f"- {name} on {fname}, D = {dim}: median ratio {fmt(ratio)}, p = {p:.1e}"
            for name, fname, dim, ratio, p in failures
        ]
        + sweep_section(results, failures, sweep)
    )
    lines = [
        "# Optimizers: validation on standard functions",
        "",
        "Generated by `experiments/validate_optimizers.py`; do not edit by hand. Command: "
        f"`python experiments/validate_optimizers.py --seeds {args.seeds} --budget-per-dim "
        f"{args.budget_per_dim} --dims {' '.join(map(str, dims))} --processes {args.processes}`."
        f" Wall time {wall / 60:.1f} min on {args.processes} processes (Python "
        f"{platform.python_version()}, NumPy {np.__version__}).",
        "",
        *interface_section(),
        "",
        *constraints_section(),
        "",
        "## Set-up",
        "",
        "- Functions (bounds as in Yao, Liu & Lin 1999): "
        + ", ".join(f"{f} [{t.low}, {t.high}]^D" for f, t in FUNCTIONS.items())
        + ".",
        f"- D = {', '.join(map(str, dims))}; budget {args.budget_per_dim} D FEs; "
        f"{args.seeds} seeds per cell; default settings throughout (below).",
        "- Seeds: run `s` on function `k` at dimension D uses "
        "`numpy.random.default_rng([s, D, k])`, the same for every optimizer.",
        "- Every global minimum is 0, at the origin (Rosenbrock: at the all-ones point), i.e. "
        "at the centre of the box; methods that contract toward the centroid of good points "
        "(GWO in particular) profit from that, and their very small costs here say little "
        "about an off-centre optimum such as a controller's gains.",
        "",
        "## Final best cost: mean (std over seeds)",
        "",
        *results_table(results, dims),
        "",
        "## Check against random search",
        "",
        f"Margin: an optimizer beats random search widely in a cell when its median final cost "
        f"is at most {MARGIN} times random search's (same budget) and a one-sided "
        f"Mann-Whitney U test over the {args.seeds} seeds gives p < {ALPHA}. The table gives "
        "median(optimizer) / median(random search).",
        "",
        *check,
        "",
        *verdict,
        "",
        *accounting_and_readings(),
        "## Settings used",
        "",
        *settings_section(dims, args.budget_per_dim),
        "",
        "## Mean CPU time per run (s)",
        "",
        *timing_table(results, dims),
        "",
    ]
    DOC.parent.mkdir(exist_ok=True)
    DOC.write_text("\n".join(lines))


def main(argv: Sequence[str] | None = None) -> None:
    """Parse arguments, run everything, write the document."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--budget-per-dim", type=int, default=3000)
    parser.add_argument("--dims", type=int, nargs="+", default=[2, 10, 30])
    parser.add_argument("--processes", type=int, default=2)
    args = parser.parse_args(argv)
    tasks = [
        (name, (), fname, dim, seed, args.budget_per_dim * dim)
        for dim in sorted(args.dims, reverse=True)
        for fname in FUNCTIONS
        for name in NAMES
        for seed in range(args.seeds)
    ]
    start = time.perf_counter()
    results = run_all(tasks, args.processes)
    sweep = sweep_tasks(random_check(results, args.dims)[1], args.budget_per_dim)
    results |= run_all(sweep, args.processes) if sweep else {}
    wall = time.perf_counter() - start
    write_doc(results, args, wall, sweep)
    print(f"{len(tasks) + len(sweep)} runs in {wall / 60:.1f} min; wrote {DOC.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
