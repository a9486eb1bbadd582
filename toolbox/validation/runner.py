"""One scenario of a design through a plant, through the step API (``docs/validation.md``).

The loop, per scenario (``N`` samples of the simulator's step ``dt``, the
controller every ``hold`` samples, as in :func:`toolbox.sim.closed_loop.simulate`)::

    plant.reset(PlantStart(u=U)); plant.set_disturbance(d); plant.set_current(...)
    for k in range(N):                        # t_k = k dt
        y = plant.output()                    # psi, r, v or beta at t_k
        ref = reference model (or the scenario's reference) at t_k
        if k % hold == 0:                     # the controller's sample
            delta_c = ctrl.step(psi + n_psi, r + n_r, beta + n_beta, *ref, t=t_k)
        plant.advance(dt, delta_c)            # command held over [t_k, t_k+1)

with the scenario's noise ``n`` (:func:`toolbox.sim.setup.scenario_rng`, the
simulator's streams). A run whose plant turns faster than
:data:`toolbox.sim.closed_loop.DIVERGENCE_RATE` stops there: it is flagged
diverged and the rest of its traces are NaN. A non-finite output (after a healthy
sample, or right after ``reset``) is the plant's fault: a :class:`PlantError`.
The controller samples that held their command (a measurement out of the step
API's ranges) are counted per culprit (:mod:`toolbox.validation.faults`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from toolbox.config import Config
from toolbox.control.base import Array
from toolbox.errors import PlantError, ToolboxError
from toolbox.sim.closed_loop import DIVERGENCE_RATE, TRACE_NAMES, Trajectories
from toolbox.sim.controller import HeadingController
from toolbox.sim.reference_model import ReferenceModel
from toolbox.sim.scenarios import Scenario, command
from toolbox.sim.signals import ScenarioSignals
from toolbox.validation.faults import HeldSamples, HeldTally
from toolbox.validation.protocol import Capabilities, PlantStart, Reading, read_output

#: Controller signals recorded from ``HeadingController.last``.
LAW_SIGNALS: tuple[str, ...] = ("e", "e_dot", "x", "nu", "u_eq", "u_st")


@dataclass(frozen=True)
class LoopInputs:
    """What a run feeds the plant besides the fin command.

    ``disturbance``: apply ``[disturbance]`` through ``set_disturbance``;
    ``current``: apply ``[plant] current_*`` through ``set_current``;
    ``delta_max``: the position limit ``delta_c_sat`` is clipped to, rad.
    """

    disturbance: bool
    current: bool
    delta_max: float


def run_scenario(
    plant: Any,
    caps: Capabilities,
    ctrl: HeadingController,
    sig: ScenarioSignals,
    scenario: Scenario,
    cfg: Config,
    inputs: LoopInputs,
) -> tuple[Trajectories, HeldSamples]:
    """Run ``scenario`` (inputs ``sig``) through ``plant`` (module docstring).

    Returns
    -------
    Trajectories
        A batch of one: the traces of :data:`~toolbox.sim.closed_loop.TRACE_NAMES`
        (``delta_c`` the law's raw command, as the simulator records it; ``delta``
        NaN when the plant reports no fin angle), the divergence flag, and the
        last state ``[v, r, psi, delta]``.
    HeldSamples
        The controller samples of the run and those on which it held its command
        (a bad measurement: the step API's fault flags), per culprit.
    """
    speed, label = cfg.plant.speed, caps.name
    call(label, "reset", plant.reset, PlantStart(speed))
    if inputs.disturbance:
        dist = cfg.disturbance
        call(label, "set_disturbance", plant.set_disturbance, lambda t: float(dist.value(t)))
    if inputs.current:
        current = (cfg.plant.current_speed, math.radians(cfg.plant.current_direction_deg))
        call(label, "set_current", plant.set_current, *current)
    ctrl.reset()
    reference = _reference(sig, scenario, cfg)
    out = {name: np.full(sig.n_steps, np.nan) for name in TRACE_NAMES}
    unwrap = Unwrap()
    held = HeldTally(sig.name)
    sent, meas, y = 0.0, (0.0, 0.0), None
    diverged = False
    for k in range(sig.n_steps):
        y = read_output(call(label, "output", plant.output), speed, label)
        _check_finite(y, label, k, sig)
        if not _healthy(y):
            diverged = True
            break
        psi = unwrap(y.psi)
        ref = reference(k)
        if k % sig.hold == 0:
            n_psi, n_r, n_beta = sig.noise[k // sig.hold]
            meas = (psi + n_psi, y.r + n_r)
            u = None if math.isnan(y.u) else y.u
            beta, t = y.beta + n_beta, float(sig.t[k])
            sent = ctrl.step(*meas, beta, *ref, speed=u, t=t)
            held.samples += 1
            if ctrl.command.held:
                speed_in = ctrl.nominal_speed if u is None else u
                given = (*meas, beta, *ref, math.nan if speed_in is None else speed_in)
                held.add(ctrl.fault, t, given)
        _record(out, k, y, psi, meas, ctrl, inputs.delta_max)
        call(label, "advance", plant.advance, sig.dt, sent)
    traces = {name: trace[None, :] for name, trace in out.items()}
    last = [math.nan] * 4 if y is None else [y.v, y.r, unwrap.last, y.delta]
    return Trajectories(sig, traces, np.array([diverged]), np.array([last])), held.result()


def call(label: str, method: str, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)``; any exception of the plant's becomes a one-line :class:`PlantError`."""
    try:
        return fn(*args)
    except ToolboxError:
        raise
    except (Exception, SystemExit) as exc:  # foreign code: report, do not crash or exit
        raise PlantError(f"plant {label}: {method}() raised {type(exc).__name__}: {exc}") from None


def _check_finite(y: Reading, label: str, k: int, sig: ScenarioSignals) -> None:
    """A non-finite output is a fault of the plant, not a divergence of the design: the
    sample before it was healthy (|r| within the divergence rate), or there was none
    (right after ``reset``). A one-line :class:`PlantError` naming the output, the time
    and the scenario (``delta`` NaN means no fin angle reported)."""
    values = {"psi": y.psi, "r": y.r, "v": y.v, "beta": y.beta}
    if not math.isnan(y.delta):
        values["delta"] = y.delta
    bad = [(key, value) for key, value in values.items() if not math.isfinite(value)]
    if bad:
        when = "right after reset(start)" if k == 0 else f"at t = {k * sig.dt:.6g} s"
        key, value = bad[0]
        raise PlantError(
            f"plant {label}: output() {key} = {value} {when} of {sig.name}: a non-finite "
            f"output is the plant's fault (a divergence is |r| > {DIVERGENCE_RATE:g} rad/s)"
        )


def _healthy(y: Reading) -> bool:
    """Finite outputs and a yaw rate below the divergence rate (the simulators' rule)."""
    values = (y.psi, y.r, y.v, y.beta) + (() if math.isnan(y.delta) else (y.delta,))
    return all(math.isfinite(v) for v in values) and abs(y.r) <= DIVERGENCE_RATE


def _reference(sig: ScenarioSignals, scenario: Scenario, cfg: Config) -> Callable[[int], Any]:
    """The reference of sample k: the step API's :class:`ReferenceModel` fed the raw
    command once per step when ``[simulation.prefilter]`` is on, else the scenario's
    own reference (steps: the command with zero derivatives; sines: exact derivatives)."""
    prefilter = cfg.simulation.prefilter
    if not prefilter.enabled:
        return lambda k: tuple(float(v) for v in sig.ref[:, k])
    model = ReferenceModel.from_prefilter(prefilter, sig.dt)
    raw = command(scenario, sig.t)
    return lambda k: model.step(float(raw[k]))


class Unwrap:
    """A continuous heading from a possibly wrapped one: a multiple of 2 pi is added
    whenever a sample jumps by more than pi from the previous one (never otherwise,
    so a continuous heading passes through unchanged, bit for bit)."""

    def __init__(self) -> None:
        self.offset, self.last = 0.0, math.nan

    def __call__(self, psi: float) -> float:
        value = psi + self.offset if self.offset else psi
        if math.isfinite(self.last) and abs(value - self.last) > math.pi:
            self.offset += 2.0 * math.pi * round((self.last - value) / (2.0 * math.pi))
            value = psi + self.offset
        self.last = value
        return value


def _record(
    out: dict[str, Array],
    k: int,
    y: Reading,
    psi: float,
    meas: tuple[float, float],
    ctrl: HeadingController,
    delta_max: float,
) -> None:
    """Sample k of the traces (the simulator's :func:`~toolbox.sim.closed_loop._record`)."""
    delta_c = ctrl.command.raw
    out["v"][k], out["r"][k], out["psi"][k], out["delta"][k] = y.v, y.r, psi, y.delta
    out["beta"][k] = y.beta
    out["psi_meas"][k], out["r_meas"][k] = meas
    for name in LAW_SIGNALS:
        out[name][k] = ctrl.last.get(name, math.nan)
    out["delta_c"][k] = delta_c
    out["delta_c_sat"][k] = min(max(delta_c, -delta_max), delta_max)
