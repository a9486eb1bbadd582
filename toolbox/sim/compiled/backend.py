"""Batch evaluation of a :class:`~toolbox.sim.setup.ClosedLoop` on the compiled kernel,
with the numpy reference path as fallback.

::

    from toolbox.sim.compiled import evaluate
    results = evaluate(closed_loop, gains)            # backend="auto"
    rmse = [res.metrics["rmse_deg"] for res in results]

Every candidate may run on its own plant (``plants``: one
:class:`~toolbox.sim.compiled.plants.PlantCase` per candidate); the kernel is the
same for every plant of one structure, and the numpy path takes the same cases.

``backend="auto"`` uses the compiled kernel when a C compiler is found (see
:func:`~toolbox.sim.compiled.build.find_compiler`) and the law rounds like numpy
(all but fosmc with ``tanh`` switching), the numpy path otherwise; ``"compiled"``
insists on the kernel, ``"numpy"`` never compiles.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.errors import ConfigError
from toolbox.sim.closed_loop import simulate
from toolbox.sim.compiled.build import (
    DEFAULT_FLAGS,
    Sample,
    build_kernel,
    find_compiler,
)
from toolbox.sim.compiled.inputs import initial_states, metrics_from_final, signal_stack
from toolbox.sim.compiled.laws import COMPILED_LAWS, matches_numpy_bitwise
from toolbox.sim.compiled.library import Kernel
from toolbox.sim.compiled.plants import (
    CaseRows,
    PlantCase,
    PlantStructure,
    disturbance_scales,
    resolve_cases,
    stacked_law,
    stacked_plant,
)
from toolbox.sim.metrics import compute_metrics, rudder_limits
from toolbox.sim.setup import ClosedLoop
from toolbox.sim.signals import ScenarioSignals
from toolbox.sim.stacked import split_batch, stack_signals, stackable

Array = NDArray[np.float64]
BACKENDS: tuple[str, ...] = ("auto", "compiled", "numpy")


@dataclass(frozen=True)
class ScenarioResult:
    """What one scenario gives for a batch of B candidates.

    Attributes
    ----------
    metrics : dict of ndarray, each (B,)
        :data:`toolbox.sim.metrics.METRIC_NAMES`; on the compiled path the
        trace-only metrics (``hf_energy_fraction``) are NaN.
    diverged : ndarray of bool, shape (B,)
        Candidates flagged as diverged.
    final_state : ndarray, shape (B, 4)
        ``[v, r, psi, delta]`` at t_N.
    backend : str
        ``"compiled"`` or ``"numpy"``.
    """

    metrics: dict[str, Array]
    diverged: NDArray[np.bool_]
    final_state: Array
    backend: str


@dataclass
class CompiledSimulator:
    """The compiled kernels of one closed loop (one per horizon N and plant structure), loaded once.

    Every call runs all its rows (candidates x scenarios, and noise realisations
    with :meth:`run_rows`) in one kernel call per horizon: each row takes its
    scenario's and realisation's inputs from its own group (see
    :data:`~toolbox.sim.compiled.kernel.GROUPED_ROWS`). Calling the simulator is
    :meth:`run`, so it serves as a tuning evaluator.

    Parameters
    ----------
    closed_loop : ClosedLoop
        Plant, law and scenario inputs.
    cache_dir : path, optional
        Kernel cache directory (default: see :func:`~toolbox.sim.compiled.build.cache_directory`).
    threads : int
        Threads the batch is split over.
    flags : tuple of str
        C compiler flags.
    isa : str
        Instruction set of the kernels (``native``, ``avx2``, ``avx512``).
    """

    closed_loop: ClosedLoop
    cache_dir: str | os.PathLike[str] | None = None
    threads: int = 2
    flags: tuple[str, ...] = DEFAULT_FLAGS
    isa: str = "native"
    kernels: dict[tuple[int, PlantStructure, bool], Kernel] = field(
        default_factory=dict, init=False
    )
    stacks: dict[tuple[int, ...], tuple[tuple[ClosedLoop, ...], Array]] = field(
        default_factory=dict, init=False
    )
    rows: CaseRows = field(default_factory=lambda: CaseRows(), init=False)

    def kernel(
        self,
        n_steps: int,
        structure: PlantStructure | None = None,
        sample: Sample | None = None,
        trace: bool = False,
    ) -> Kernel:
        """The kernel for horizon ``n_steps`` and plant ``structure`` (default: the
        closed loop's), built or loaded on first use (``sample``: a batch to choose
        the blocking on; ``trace``: the trace kernel; see
        :func:`~toolbox.sim.compiled.build.build_kernel`)."""
        cl, sig = self.closed_loop, self.closed_loop.signals[0]
        key = (n_steps, structure or PlantStructure.of(cl.model), trace)
        if key not in self.kernels:
            self.kernels[key] = build_kernel(
                key[1], cl.law, sig.dt, sig.hold, n_steps, self.cache_dir, self.flags,
                isa=self.isa, sample=sample, trace=trace,
            )  # fmt: skip
        return self.kernels[key]

    def __call__(
        self,
        gains: ArrayLike,
        x0: ArrayLike | None = None,
        plants: Sequence[PlantCase] | None = None,
    ) -> list[ScenarioResult]:
        """:meth:`run` (a simulator is an evaluator)."""
        return self.run(gains, x0, plants)

    def run(
        self,
        gains: ArrayLike,
        x0: ArrayLike | None = None,
        plants: Sequence[PlantCase] | None = None,
    ) -> list[ScenarioResult]:
        """Simulate a batch of gains (B, G) over every scenario of the closed loop.

        Parameters
        ----------
        gains : array_like, shape (B, G) or (G,)
            One row of gains per candidate.
        x0 : array_like, shape (B, 4) or (4,), optional
            Initial plant state; default at rest on heading 0.
        plants : sequence of PlantCase, optional
            One plant per candidate (length B); default the closed loop's plant
            and law for every candidate.
        """
        return self.run_rows(gains, x0, plants)

    def run_rows(
        self,
        gains: ArrayLike,
        x0: ArrayLike | None = None,
        plants: Sequence[PlantCase] | None = None,
        noise: ArrayLike | None = None,
        loops: Sequence[ClosedLoop] = (),
    ) -> list[ScenarioResult]:
        """Rows of gains (R, G), each on its plant and noise realisation, every scenario.

        Parameters
        ----------
        gains, x0, plants
            As for :meth:`run`, one per row.
        noise : array_like of int, shape (R,), optional
            Each row's noise realisation: 0 is this closed loop's scenario
            signals, ``k`` those of ``loops[k - 1]`` (the same law and scenarios
            on another noise seed). Default: every row on 0.
        loops : sequence of ClosedLoop
            The closed loops of the further realisations.

        Returns
        -------
        list of ScenarioResult
            One per scenario, over the R rows in their order: one kernel call per
            horizon for every row, scenario and realisation.
        """
        cl = self.closed_loop
        g = cl.law.check_gains(gains)
        n = g.shape[0]
        x = initial_plant_state(x0, n)
        cases, matrix = self.rows.resolve(cl.law, cl.model, plants, n)
        structure = PlantStructure.of(*{id(c.model): c.model for c in cases}.values())
        realisation = _realisations(noise, n, len(loops))
        sets = [cl.signals, *(loop.signals for loop in loops)]
        ms = cl.config.metrics
        results: list[ScenarioResult | None] = [None] * len(cl.signals)
        for n_steps, scenarios in by_horizon(cl.signals).items():
            view = self.input_stack(sets, scenarios, loops)
            sigs = [cl.signals[s] for s in scenarios]
            s0 = initial_states(cl.law, g, x, sigs, ms, matrix)
            groups = (np.arange(len(scenarios))[:, None] * len(sets) + realisation).ravel()
            order = np.argsort(groups, kind="stable")  # rows of one group side by side
            sample = (s0[order], view, groups[order])
            final = np.empty_like(s0)
            kernel = self.kernel(n_steps, structure, sample)
            final[order] = kernel.run(sample[0], view, self.threads, sample[2])
            metrics, diverged, state = metrics_from_final(final, cl.law, sigs, x, ms)
            for i, s in enumerate(scenarios):
                part = slice(i * n, (i + 1) * n)
                mine = {k: v[part] for k, v in metrics.items()}
                results[s] = ScenarioResult(mine, diverged[part], state[part], "compiled")
        return [r for r in results if r is not None]

    def input_stack(
        self,
        sets: Sequence[Sequence[ScenarioSignals]],
        scenarios: list[int],
        loops: Sequence[ClosedLoop],
    ) -> Array:
        """The kernel inputs of ``scenarios`` on every realisation (group ``i K + k`` is
        scenario ``scenarios[i]`` on realisation ``k``), built once per set of loops."""
        key = (*scenarios, -1, *(id(loop) for loop in loops))
        if key not in self.stacks:
            ms = self.closed_loop.config.metrics
            signals = [sigs[s] for s in scenarios for sigs in sets]
            self.stacks[key] = (tuple(loops), signal_stack(signals, ms))  # the loops pin their ids
        return self.stacks[key][1]


def by_horizon(signals: Sequence[ScenarioSignals]) -> dict[int, list[int]]:
    """Scenario indices by horizon N (one kernel call each)."""
    out: dict[int, list[int]] = {}
    for i, sig in enumerate(signals):
        out.setdefault(sig.n_steps, []).append(i)
    return out


def _realisations(noise: ArrayLike | None, rows: int, extra: int) -> NDArray[np.int64]:
    """Each row's noise realisation (rows,), checked against the ``extra`` further loops."""
    if noise is None:
        return np.zeros(rows, dtype=np.int64)
    out = np.asarray(noise, dtype=np.int64).reshape(-1)
    if out.shape != (rows,) or (out.size and (out.min() < 0 or out.max() > extra)):
        raise ConfigError(f"noise realisations: need {rows} indices in 0..{extra}")
    return out


def initial_plant_state(x0: ArrayLike | None, batch: int) -> Array:
    """``x0`` as (B, 4), default at rest on heading 0."""
    if x0 is None:
        return np.zeros((batch, 4))
    return np.array(np.broadcast_to(np.asarray(x0, dtype=float), (batch, 4)))


def numpy_results(
    closed_loop: ClosedLoop,
    gains: ArrayLike,
    x0: ArrayLike | None = None,
    plants: Sequence[PlantCase] | None = None,
) -> list[ScenarioResult]:
    """The reference path: :func:`~toolbox.sim.closed_loop.simulate` and full metrics.

    Arguments as for :meth:`CompiledSimulator.run`; with ``plants`` the plant,
    the laws' nominal models and rudder limits are (B,) arrays.
    """
    cl = closed_loop
    g = cl.law.check_gains(gains)
    b = g.shape[0]
    x = initial_plant_state(x0, b)
    cases = None if plants is None else resolve_cases(cl.law, cl.model, plants, b)
    model, law, scale = _numpy_plants(cl, cases, 1)
    limits = rudder_limits(model)
    n_s = len(cl.signals)
    if n_s > 1 and stackable(cl.signals):  # every scenario in one batch (bit-identical)
        wide = _numpy_plants(cl, cases, n_s)
        big = simulate(wide[0], wide[1], np.tile(g, (n_s, 1)), stack_signals(cl.signals, b),
                       np.tile(x, (n_s, 1)), wide[2])  # fmt: skip
        trajs = split_batch(big, cl.signals, b)
    else:
        trajs = [simulate(model, law, g, sig, x, scale) for sig in cl.signals]
    return [
        ScenarioResult(
            compute_metrics(tr, cl.config.metrics, *limits), tr.diverged, tr.final_state, "numpy"
        )
        for tr in trajs
    ]


def _numpy_plants(
    cl: ClosedLoop, cases: list[PlantCase] | None, copies: int
) -> tuple[Any, Any, Array | None]:
    """Plant, law and disturbance factors of the numpy path for ``copies`` stacked scenarios:
    the closed loop's own (scalars), or the cases' as (copies B,) arrays."""
    if cases is None:
        return cl.model, cl.law, None
    rows = cases * copies
    return stacked_plant(rows), stacked_law(rows), disturbance_scales(rows)


def compiled_available(closed_loop: ClosedLoop, exact: bool = True) -> bool:
    """True when a C compiler is found and the law has a compiled kernel.

    With ``exact`` (what ``backend="auto"`` asks) the kernel must also round
    exactly like numpy (not so for fosmc with ``tanh`` switching, see
    :func:`~toolbox.sim.compiled.laws.matches_numpy_bitwise`).
    """
    law = closed_loop.law
    usable = matches_numpy_bitwise(law) if exact else law.name in COMPILED_LAWS
    return find_compiler() is not None and usable


def evaluate(
    closed_loop: ClosedLoop,
    gains: ArrayLike,
    backend: str = "auto",
    cache_dir: str | os.PathLike[str] | None = None,
    threads: int = 2,
    plants: Sequence[PlantCase] | None = None,
) -> list[ScenarioResult]:
    """Metrics of a batch of gains (B, G) for every scenario, on the chosen backend.

    Parameters
    ----------
    closed_loop : ClosedLoop
        Plant, law and scenario inputs.
    gains : array_like, shape (B, G) or (G,)
        One row of gains per candidate.
    backend : {"auto", "compiled", "numpy"}
        See the module docstring.
    cache_dir : path, optional
        Kernel cache directory.
    threads : int
        Threads for the compiled path.
    plants : sequence of PlantCase, optional
        One plant per candidate (see :meth:`CompiledSimulator.run`).
    """
    if backend not in BACKENDS:
        raise ConfigError(f"backend {backend!r}: expected one of {', '.join(BACKENDS)}")
    use_compiled = backend == "compiled" or (backend == "auto" and compiled_available(closed_loop))
    if not use_compiled:
        return numpy_results(closed_loop, gains, plants=plants)
    return CompiledSimulator(closed_loop, cache_dir, threads).run(gains, plants=plants)
