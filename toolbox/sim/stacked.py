"""Every scenario of a closed loop in one numpy batch (full traces, bit-identical).

The numpy path (:func:`toolbox.sim.closed_loop.simulate`) steps through time in
Python, so simulating four scenarios one after the other pays the per-step
overhead four times. Scenarios that share the time grid (``dt``, ``hold``, ``t``)
differ only in their inputs (reference, disturbance, noise), and those may be
(B,) arrays as well as scalars: :func:`simulate_scenarios` stacks them on the
batch axis, runs one batch of ``S x B`` rows and splits the traces back per
scenario. Every row's arithmetic is the same element-wise IEEE operations as
in its own run, so the traces, metrics and final states are bit for bit those
of :meth:`toolbox.sim.setup.ClosedLoop.simulate` (``tests/test_sim_stacked.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from toolbox.control.base import Array
from toolbox.sim.closed_loop import Trajectories, simulate
from toolbox.sim.setup import ClosedLoop
from toolbox.sim.signals import ScenarioSignals


def stackable(signals: Sequence[ScenarioSignals]) -> bool:
    """True when the scenarios share ``dt``, ``hold`` and the sample times ``t``."""
    first = signals[0]
    return all(
        s.dt == first.dt
        and s.hold == first.hold
        and s.t.shape == first.t.shape
        and s.noise.shape == first.noise.shape
        and np.array_equal(s.t, first.t)
        for s in signals[1:]
    )


def stack_signals(signals: Sequence[ScenarioSignals], batch: int) -> ScenarioSignals:
    """The inputs of ``S`` scenarios for ``S x batch`` rows (scenario-major).

    Returns
    -------
    ScenarioSignals
        ``ref`` and ``dist`` of shape (3, N, S * batch), ``noise`` (K, 3, S * batch):
        row ``s * batch + b`` carries scenario ``s``'s inputs.
    """

    def rows(arrays: list[Array]) -> Array:
        return np.repeat(np.stack(arrays, axis=-1), batch, axis=-1)

    first = signals[0]
    return replace(
        first,
        name="+".join(s.name for s in signals),
        ref=rows([s.ref for s in signals]),
        dist=rows([s.dist for s in signals]),
        noise=rows([s.noise for s in signals]),
    )


def simulate_scenarios(loop: ClosedLoop, gains: Array, backend: str = "auto") -> list[Trajectories]:
    """:meth:`ClosedLoop.simulate <toolbox.sim.setup.ClosedLoop.simulate>` as one batch.

    Parameters
    ----------
    loop : ClosedLoop
        Plant, law and the scenarios' inputs.
    gains : ndarray, shape (B, G) or (G,)
        Candidates.
    backend : {"auto", "numpy"}
        ``auto``: the compiled trace kernel when a C compiler is present and the
        law rounds exactly like numpy (:func:`toolbox.sim.compiled.compiled_available`;
        :mod:`toolbox.sim.compiled.traces`: the same traces bit for bit, in one
        kernel call), else numpy; ``numpy``: always numpy.

    Returns
    -------
    list of Trajectories
        One per scenario of ``loop``, each with (B, N) traces; identical to
        ``loop.simulate(gains)``. On numpy, scenarios on different time grids
        fall back to that call.
    """
    gains = loop.law.check_gains(gains)
    if backend == "auto":
        from toolbox.sim.compiled import CompiledSimulator, compiled_available

        if compiled_available(loop):
            from toolbox.sim.compiled.traces import compiled_trajectories

            return compiled_trajectories(CompiledSimulator(loop), gains)
    if len(loop.signals) < 2 or not stackable(loop.signals):
        return loop.simulate(gains)
    b = gains.shape[0]
    stacked = stack_signals(loop.signals, b)
    big = simulate(loop.model, loop.law, np.tile(gains, (len(loop.signals), 1)), stacked)
    return split_batch(big, loop.signals, b)


def split_batch(
    big: Trajectories, signals: Sequence[ScenarioSignals], b: int
) -> list[Trajectories]:
    """The traces of one stacked batch (scenario-major, ``b`` rows each) per scenario."""
    out = []
    for s, sig in enumerate(signals):
        part = slice(s * b, (s + 1) * b)
        traces = {name: np.ascontiguousarray(tr[part]) for name, tr in big.traces.items()}
        out.append(Trajectories(sig, traces, big.diverged[part].copy(), big.final_state[part]))
    return out
