"""One sample of the single-vehicle controller, written once for every backend.

:func:`controller_sample` is what :class:`~toolbox.sim.controller.HeadingController`
computes between its input checks and its state update, and what the exported C
(:mod:`toolbox.export`) is generated from, on CasADi symbols::

    ratio        = speed / U0                       (nominal model at the measured speed)
    C1h, C2h, C3h = C1h0 ratio, C2h0 ratio^2, C3h0 ratio^2
                   (+ C1h_c (1 - ratio), C2h_c (ratio - ratio^2) with speed parts)
    raw, z_next  = law.control(gains, z, (psi, r, beta), (psi_d, psi_d_dot, psi_d_ddot))
    out          = actuator.command(raw, previous, dt)           (command-side limits)

``U0`` is the speed the law's nominal model was built for (``None``: the model is
used as built and ``speed`` is not read). The step inputs, their order and the
range outside which a sample is held (:data:`INPUTS`, :data:`INPUT_RANGES`) are
shared by the step API and the C. The speed parts ``(C1h_c, C2h_c)`` are those of a
hull with speed-independent damping (:mod:`toolbox.control.nominal`), ``None`` otherwise.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from toolbox.control.base import HeadingLaw, Measurement, NominalModel, Reference
from toolbox.control.nominal import law_at_speed
from toolbox.ops.numeric import Ops
from toolbox.plant.actuator import Actuator
from toolbox.plant.params import SPEED_MAX, SPEED_MIN

#: The step's inputs, in the order of ``HeadingController.step`` and ``hc_step``.
INPUTS: tuple[str, ...] = ("psi", "r", "beta", "psi_d", "psi_d_dot", "psi_d_ddot", "speed")
#: Units of :data:`INPUTS`.
INPUT_UNITS: tuple[str, ...] = ("rad", "rad/s", "rad", "rad", "rad/s", "rad/s^2", "m/s")
#: Heading-like inputs beyond this (rad, about 160 000 turns) are taken as a broken sensor.
ANGLE_MAX = 1e6
#: Yaw rates beyond this (rad/s) are a broken sensor or a diverged vehicle (the
#: simulator's divergence rate, :data:`toolbox.sim.closed_loop.DIVERGENCE_RATE`).
RATE_MAX = 20.0
#: Reference accelerations beyond this (rad/s^2) are a broken reference.
ACCELERATION_MAX = 1e3
#: Surge speeds the nominal model is scaled to, m/s (the plant's admissible range,
#: :data:`~toolbox.plant.params.SPEED_MIN`: at 0 the model's rudder gain vanishes).
SPEED_RANGE = (SPEED_MIN, SPEED_MAX)
#: ``(low, high)`` of each input: outside (or NaN), the sample is held.
INPUT_RANGES: tuple[tuple[float, float], ...] = (
    (-ANGLE_MAX, ANGLE_MAX),
    (-RATE_MAX, RATE_MAX),
    (-0.5 * math.pi, 0.5 * math.pi),
    (-ANGLE_MAX, ANGLE_MAX),
    (-RATE_MAX, RATE_MAX),
    (-ACCELERATION_MAX, ACCELERATION_MAX),
    SPEED_RANGE,
)


def controller_sample(
    law: HeadingLaw,
    gains: Sequence[Any],
    z0: Any,
    previous: Any,
    u: Sequence[Any],
    nominal_speed: Any | None,
    actuator: Actuator | None,
    ops: Ops,
    speed_parts: tuple[Any, Any] | None = None,
) -> tuple[Any, Any, Any, dict[str, Any]]:
    """``(out, raw, z_next, aux)`` for one sample (module equations).

    Parameters
    ----------
    law : HeadingLaw
        The law; its nominal model is the one at ``nominal_speed``.
    gains : sequence
        Gain columns in ``law.gain_names`` order (arrays of shape (B,) or symbols).
    z0 : array, symbol or None
        The law's state (``None`` for a law without one).
    previous : like the inputs
        The previous output, rad (the command rate limit's start).
    u : sequence of 7
        :data:`INPUTS`, SI units.
    nominal_speed : float, symbol or None
        ``U0``, m/s; ``None``: no speed scaling.
    actuator : Actuator or None
        Command-side limits of the output; ``None``: the raw command.
    ops : Ops
        Operation bundle of the backend.
    speed_parts : pair, optional
        ``(C1h_c 1/s, C2h_c 1/s^2)`` (:func:`toolbox.control.nominal.scaled`); default none.
    """
    psi, r, beta, psi_d, psi_d_dot, psi_d_ddot, speed = u
    ratio = None if nominal_speed is None else speed / nominal_speed
    scaled = law_at_speed(law, ratio, speed_parts)
    meas, ref = Measurement(psi, r, beta), Reference(psi_d, psi_d_dot, psi_d_ddot)
    raw, z_next, aux = scaled.control(gains, z0, meas, ref, ops)
    out = raw if actuator is None else actuator.command(raw, previous, law.dt, ops)
    return out, raw, z_next, aux


def parameter_names(law: HeadingLaw, scaled: bool, parts: bool = False) -> tuple[str, ...]:
    """The numbers a sample reads besides its inputs and state, in :func:`sample_function`'s
    order: the gains, the nominal model ``C1h0, C2h0, C3h0`` (1/s, 1/s^2, 1/s^2), when
    the model follows the speed (``scaled``) the speed ``U0`` (m/s) it is at and, with
    speed ``parts``, ``C1h_c, C2h_c`` (1/s, 1/s^2); then a speed-scheduled law's
    ``C3h_design`` (1/s^2)."""
    design = ("C3h_design",) if getattr(law, "design_C3h", None) is not None else ()
    if getattr(law, "nominal", None) is None:
        return (*law.gain_names, *design)
    speed = (("U0",) + (("C1h_c", "C2h_c") if parts else ())) if scaled else ()
    return (*law.gain_names, "C1h0", "C2h0", "C3h0", *speed, *design)


def parameter_values(
    law: HeadingLaw,
    gains: Sequence[float],
    nominal_speed: float | None,
    speed_parts: tuple[float, float] | None = None,
) -> tuple[float, ...]:
    """The values of :func:`parameter_names` for ``law``, one row of ``gains``,
    ``nominal_speed`` (m/s or ``None``) and ``speed_parts`` (or ``None``)."""
    nominal = getattr(law, "nominal", None)
    values = [float(g) for g in gains]
    if nominal is not None:
        values += [float(nominal.C1h), float(nominal.C2h), float(nominal.C3h)]
        if nominal_speed is not None:
            values += [float(nominal_speed), *map(float, speed_parts or ())]
    design = getattr(law, "design_C3h", None)
    return tuple(values + ([] if design is None else [float(design)]))


def sample_function(
    law: HeadingLaw, actuator: Actuator | None, scaled: bool, parts: bool = False
) -> Any:
    """:func:`controller_sample` on CasADi symbols: ``(u, z, prev, p) -> [out, raw, z_next]``.

    ``u`` has the 7 :data:`INPUTS`, ``z`` the law's ``max(1, n_states)`` states (one
    dummy, passed through, for a law without), ``prev`` the previous output and ``p``
    the :func:`parameter_names`: symbols, so that no number of the design is folded
    into the graph and every operation is the one numpy runs. The law's structure
    (discretisation, switching, options, sample period, rudder limit) and the
    actuator's command-side limits are compiled in; ``parts``: the model follows the
    speed with speed parts (:func:`controller_sample`).
    """
    import casadi as ca

    from toolbox.ops.symbolic import CASADI

    names = parameter_names(law, scaled, parts)
    n_g, nz = len(law.gain_names), max(1, law.n_states)
    u, z, prev, p = (
        ca.SX.sym(n, k) for n, k in (("u", 7), ("z", nz), ("prev", 1), ("p", len(names)))
    )
    at = {name: p[i] for i, name in enumerate(names)}
    if "C1h0" in at:
        symbols = NominalModel(at["C1h0"], at["C2h0"], at["C3h0"])  # type: ignore[arg-type]
        law = replace(law, nominal=symbols)  # type: ignore[type-var]
    if "C3h_design" in at:
        law = replace(law, design_C3h=at["C3h_design"])  # type: ignore[type-var]
    speed_parts = (at["C1h_c"], at["C2h_c"]) if "C1h_c" in at else None
    out, raw, z_next, _ = controller_sample(
        law, [p[i] for i in range(n_g)], z[0] if law.n_states else None, prev,
        [u[i] for i in range(len(INPUTS))], at.get("U0"), actuator, CASADI, speed_parts,
    )  # fmt: skip
    state = z_next if law.n_states else z[0]
    res = ca.vertcat(out, raw, state, *[z[i] for i in range(1, nz)])
    return ca.Function("sample", [u, z, prev, p], [res], ["u", "z", "prev", "p"], ["res"])


@functools.lru_cache(maxsize=64)
def inputs_read(law: HeadingLaw, actuator: Actuator | None, scaled: bool) -> tuple[bool, ...]:
    """Which of :data:`INPUTS` one sample reads (structurally, from
    :func:`sample_function`'s graph, which the exported C is).

    An input the law never reads (``beta`` with ``use_beta = false``, the speed of a
    law without a nominal model, ...) cannot make a sample bad; ``scaled`` says
    whether the nominal model follows the speed.
    """
    import casadi as ca

    fn = sample_function(law, actuator, scaled)
    u = fn.sx_in(0)
    res = fn.call([u, *fn.sx_in()[1:]])[0]
    return tuple(bool(ca.depends_on(res, u[i])) for i in range(len(INPUTS)))


def bad_inputs(values: Sequence[float], read: Sequence[bool]) -> tuple[str, ...]:
    """Names of the read inputs that are NaN or outside :data:`INPUT_RANGES`."""
    return tuple(
        name
        for name, v, used, (low, high) in zip(INPUTS, values, read, INPUT_RANGES, strict=True)
        if used and not low <= v <= high
    )


def usable_command(value: float) -> bool:
    """True for a heading command within the heading range of :data:`INPUT_RANGES`
    (so not NaN): what ``ReferenceModel.step`` and ``hc_reference`` filter."""
    low, high = INPUT_RANGES[INPUTS.index("psi_d")]
    return low <= value <= high
