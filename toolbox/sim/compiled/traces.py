"""Full closed-loop traces from the compiled kernel, bit for bit those of the numpy path.

A trace kernel (:func:`~toolbox.sim.compiled.kernel.trace_function`) runs the
same step as the metric kernel and records, at every step, the plant state at
t_k, the held command and the law's signals as evaluated at t_k
(:data:`~toolbox.sim.compiled.kernel.RECORDS`). Every candidate's step is the
same IEEE operations as the numpy path's (that is why their final states agree
bit for bit), so the recorded values are the numpy path's too. The traces the
numpy path derives from them are derived here in numpy with the same
operations: the sideslip ``v / U``, the measurements ``psi + n_psi`` and
``r + n_r`` and the law's signals held from the last controller sample, the
saturated command ``clip(delta_c)``. Metrics then come from
:func:`toolbox.sim.metrics.compute_metrics` on these traces, as on the numpy path
(``hf_energy_fraction`` included), so ``sosmc simulate`` and the recorded winner
of a tuning run give the numbers they gave before, in milliseconds.

Every scenario runs in one kernel call (one per horizon), each on its own
input group.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.sim.closed_loop import TRACE_NAMES, Trajectories
from toolbox.sim.compiled.backend import CompiledSimulator, by_horizon, initial_plant_state
from toolbox.sim.compiled.inputs import initial_states
from toolbox.sim.compiled.kernel import LAW_SIGNALS, RECORDS
from toolbox.sim.compiled.plants import PlantStructure
from toolbox.sim.setup import ClosedLoop
from toolbox.sim.signals import ScenarioSignals

Array = NDArray[np.float64]


def compiled_trajectories(
    sim: CompiledSimulator, gains: ArrayLike, x0: ArrayLike | None = None
) -> list[Trajectories]:
    """The traces of a batch of gains (B, G) over every scenario of ``sim``'s closed loop.

    Parameters
    ----------
    sim : CompiledSimulator
        The closed loop and its kernels (the trace kernel is built or loaded once).
    gains : array_like, shape (B, G) or (G,)
        One row of gains per candidate.
    x0 : array_like, shape (B, 4) or (4,), optional
        Initial plant state; default at rest on heading 0.

    Returns
    -------
    list of Trajectories
        One per scenario, each with (B, N) traces: those of
        :meth:`ClosedLoop.simulate <toolbox.sim.setup.ClosedLoop.simulate>` bit for bit.
    """
    cl = sim.closed_loop
    g = cl.law.check_gains(gains)
    n = g.shape[0]
    x = initial_plant_state(x0, n)
    _, matrix = sim.rows.resolve(cl.law, cl.model, None, n)
    structure, ms = PlantStructure.of(cl.model), cl.config.metrics
    out: list[Trajectories | None] = [None] * len(cl.signals)
    for n_steps, scenarios in by_horizon(cl.signals).items():
        view = sim.input_stack([cl.signals], scenarios, ())
        s0 = initial_states(cl.law, g, x, [cl.signals[s] for s in scenarios], ms, matrix)
        groups = np.repeat(np.arange(len(scenarios)), n)
        kernel = sim.kernel(n_steps, structure, trace=True)
        final, rec = kernel.run_records(s0, view, sim.threads, groups)
        for i, s in enumerate(scenarios):
            part = slice(i * n, (i + 1) * n)
            out[s] = trajectories_from_records(cl, cl.signals[s], final[part], rec[part])
    return [t for t in out if t is not None]


def trajectories_from_records(
    cl: ClosedLoop, sig: ScenarioSignals, final: Array, rec: Array
) -> Trajectories:
    """:class:`Trajectories` of one scenario from a trace kernel's output.

    ``final`` (B, n_state) are the carried vectors at t_N, ``rec`` (B, len(RECORDS), N)
    the records of every step.
    """
    raw = {name: rec[:, j] for j, name in enumerate(RECORDS)}
    k = np.arange(sig.n_steps)
    held = (k // sig.hold) * sig.hold  # the controller sample each step holds
    noise = sig.noise[k // sig.hold]
    model = cl.model
    traces = {
        "v": raw["v"],
        "r": raw["r"],
        "psi": raw["psi"],
        "delta": raw["delta"],
        "beta": raw["v"] / model.speed,
        "psi_meas": raw["psi"][:, held] + noise[:, 0],
        "r_meas": raw["r"][:, held] + noise[:, 1],
        **{name: raw[name][:, held] for name in LAW_SIGNALS},
        "delta_c": raw["delta_c"],
        "delta_c_sat": np.clip(raw["delta_c"], -model.delta_max, model.delta_max),
    }
    first = 5 + max(1, cl.law.n_states)  # the diverged flag: the first accumulator
    return Trajectories(
        sig,
        {name: np.ascontiguousarray(traces[name]) for name in TRACE_NAMES},
        final[:, first] > 0.5,
        np.ascontiguousarray(final[:, :4]),
    )
