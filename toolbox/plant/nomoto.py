"""Linearised Nomoto model with python-control (SPEC section 1.2).

The nonlinear plant (:func:`toolbox.plant.model.rhs`) becomes a
:func:`control.nlsys` with named signals (:func:`plant_nlsys`, and
:func:`hull_nlsys` for the bare hull), the straight-ahead operating point is found
with :func:`control.find_operating_point`, and the state-space model is built from
the exact Jacobians of the same ``rhs`` evaluated on CasADi symbols (no finite
differences). From the transfer function ``r/delta`` follow the second-order
Nomoto parameters::

    r/delta = K (1 + T3 s) / ((1 + T1 s)(1 + T2 s)),   T = T1 + T2 - T3

(``T1 >= T2``; a negative ``T2`` is the signature of the unstable sway-yaw pole).
With the rudder servo the loop gains the factor ``1 / (1 + T_delta s)`` and the
first-order equivalent becomes ``T = T1 + T2 + T_delta - T3``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import control
import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError
from toolbox.ops.numeric import NUMPY, Ops
from toolbox.plant.model import STATE_NAMES, PaperForm, SwayYawModel, rhs

Array = NDArray[np.float64]
#: Inputs of :func:`plant_nlsys`: commanded rudder (rad), yaw disturbance (rad/s^2).
PLANT_INPUTS: tuple[str, ...] = ("delta_c", "d")
#: States of :func:`hull_nlsys` (the rudder is its input ``delta``).
HULL_STATES: tuple[str, ...] = STATE_NAMES[:3]
#: ``f(model, x, u, ops) -> x_dot`` of one of the two systems below.
Dynamics = Callable[[SwayYawModel, Sequence[Any], Sequence[Any], Ops], tuple[Any, ...]]


def _plant_dynamics(model: SwayYawModel, x: Sequence[Any], u: Sequence[Any], ops: Ops) -> tuple:
    """States ``v, r, psi, delta``; inputs ``delta_c, d``."""
    return rhs(model, x, u[0], u[1], ops)


def _hull_dynamics(model: SwayYawModel, x: Sequence[Any], u: Sequence[Any], ops: Ops) -> tuple:
    """States ``v, r, psi``; input the actual rudder ``delta``; no disturbance."""
    return rhs(model, (x[0], x[1], x[2], u[0]), u[0], 0.0, ops)[:3]


def _nlsys(
    model: SwayYawModel,
    dynamics: Dynamics,
    states: tuple[str, ...],
    inputs: tuple[str, ...],
    name: str,
) -> control.NonlinearIOSystem:
    """``dynamics`` as a python-control system; parameter ``U`` (m/s) sets the speed."""

    @functools.lru_cache(maxsize=8)
    def at_speed(speed: float) -> SwayYawModel:
        return model if speed == model.speed else replace(model, speed=speed)

    def updfcn(t: float, x: Array, u: Array, params: dict[str, Any]) -> Array:
        plant = at_speed(float(params.get("U", model.speed)))
        return np.array(dynamics(plant, tuple(x), tuple(np.atleast_1d(u)), NUMPY), dtype=float)

    return control.nlsys(
        updfcn,
        None,
        states=list(states),
        inputs=list(inputs),
        outputs=list(states),
        params={"U": model.speed},
        name=name,
    )


def plant_nlsys(model: SwayYawModel) -> control.NonlinearIOSystem:
    """The plant with servo as a python-control nonlinear I/O system.

    States ``v, r, psi, delta`` (outputs likewise), inputs ``delta_c`` (rad) and
    ``d`` (rad/s^2), parameter ``U`` (surge speed, m/s; default ``model.speed``).
    The update function is :func:`toolbox.plant.model.rhs` (saturation, rate limit
    and current included).
    """
    return _nlsys(model, _plant_dynamics, STATE_NAMES, PLANT_INPUTS, "auv")


def hull_nlsys(model: SwayYawModel) -> control.NonlinearIOSystem:
    """The bare hull: states ``v, r, psi``, input the actual rudder ``delta``, parameter ``U``."""
    return _nlsys(model, _hull_dynamics, HULL_STATES, ("delta",), "auv_hull")


def linear_model(
    model: SwayYawModel, dynamics: Dynamics, sys: control.NonlinearIOSystem
) -> control.StateSpace:
    """State-space model of ``sys`` at its straight-ahead point, exact Jacobians.

    ``A = df/dx`` and ``B = df/du`` of ``dynamics`` (the update function of
    ``sys``) are differentiated by CasADi; ``C = I``, ``D = 0``; signal names are
    those of ``sys``.
    """
    import casadi as ca

    from toolbox.ops.symbolic import CASADI

    x_op, u_op = straight_ahead(sys, sys.nstates)
    x, u = ca.SX.sym("x", sys.nstates), ca.SX.sym("u", sys.ninputs)
    xs, us = [x[i] for i in range(sys.nstates)], [u[i] for i in range(sys.ninputs)]
    f = ca.vertcat(*dynamics(model, xs, us, CASADI))
    jac = ca.Function("plant_jacobians", [x, u], [ca.jacobian(f, x), ca.jacobian(f, u)])
    A, B = (np.array(m, dtype=float) for m in jac(x_op, u_op))
    return _named_ss(A, B, sys.state_labels, sys.input_labels, f"{sys.name}$linearized")


def _named_ss(
    A: Array, B: Array, states: list[str], inputs: list[str], name: str
) -> control.StateSpace:
    """``control.ss(A, B, I, 0)`` with named states (= outputs) and inputs."""
    n, m = B.shape
    return control.ss(
        A, B, np.eye(n), np.zeros((n, m)), states=states, inputs=inputs, outputs=states, name=name
    )


@dataclass(frozen=True)
class NomotoParameters:
    """Nomoto parameters of ``r/delta``: K (1/s), T1, T2, T3, T (s), poles (rad/s)."""

    K: float
    T1: float
    T2: float
    T3: float
    T: float
    poles: tuple[complex, ...]


@dataclass(frozen=True)
class LinearAnalysis:
    """Result of :func:`linearise`: the state-space models and their Nomoto forms.

    ``hull`` (input ``delta``), ``with_servo`` (input ``delta_c``) and ``plant``
    (inputs ``delta_c`` and ``d``, the linearisation of :func:`plant_nlsys`).
    """

    paper_form: PaperForm
    hull: control.StateSpace
    with_servo: control.StateSpace
    nomoto: NomotoParameters
    nomoto_servo: NomotoParameters
    tf_r: control.TransferFunction
    tf_psi: control.TransferFunction
    rudder_time_constant: float
    plant: control.StateSpace


def _nomoto_from_tf(tf: control.TransferFunction, extra_lag: float = 0.0) -> NomotoParameters:
    """K, T1, T2, T3 of a (minimal) ``r/delta`` with two poles and at most one zero.

    A first-order ``r/delta`` (yaw decoupled from sway) gives ``T2 = T3 = 0``.
    """
    num = np.trim_zeros(np.real(tf.num[0][0]), "f")
    den = np.real(tf.den[0][0])
    poles = np.roots(den)
    sway_yaw = (
        [p for p in poles if not np.isclose(p, -1.0 / extra_lag)] if extra_lag else list(poles)
    )
    K = float(num[-1] / den[-1])
    T3 = float(num[-2] / num[-1]) if num.size > 1 else 0.0
    T1, T2 = ([*sorted((float(np.real(-1.0 / p)) for p in sway_yaw), reverse=True), 0.0])[:2]
    return NomotoParameters(
        K, T1, T2, T3, T1 + T2 + extra_lag - T3, tuple(complex(p) for p in poles)
    )


def straight_ahead(sys: control.NonlinearIOSystem, n_states: int) -> tuple[Array, Array]:
    """Equilibrium with zero inputs, found from a perturbed guess (v = 0.02, r = 0.01).

    Heading is a free integrator (any psi is an equilibrium); it is reported as 0.
    """
    guess = np.zeros(n_states)
    guess[:2] = (0.02, 0.01)
    op = control.find_operating_point(sys, guess, np.zeros(sys.ninputs), return_result=True)
    if not op.result.success or np.max(np.abs(op.states[:2])) > 1e-9:
        raise RuntimeError(f"straight-ahead operating point not found: {op.result.message}")
    states = np.array(op.states, dtype=float)
    states[2] = 0.0
    return states, np.array(op.inputs, dtype=float)


def linearise(model: SwayYawModel) -> LinearAnalysis:
    """Linearise straight ahead (v = r = 0, delta = 0) at the model's surge speed.

    ``toolbox.linearise`` (:func:`toolbox.sim.setup.linearise`) takes a config as well.
    """
    if not isinstance(model, SwayYawModel):
        text = repr(model) if len(repr(model)) <= 40 else f"a {type(model).__name__}"
        raise ConfigError(
            f"linearise: model = {text} must be a SwayYawModel (toolbox.linearise takes a Config)"
        )
    hull = linear_model(model, _hull_dynamics, hull_nlsys(model))
    plant = linear_model(model, _plant_dynamics, plant_nlsys(model))
    with_servo = _named_ss(
        plant.A, plant.B[:, :1], plant.state_labels, plant.input_labels[:1], "auv$linearized"
    )
    tf_r = control.minreal(control.ss2tf(hull[1, 0]), verbose=False)
    tf_psi = control.minreal(control.ss2tf(hull[2, 0]), verbose=False)
    tf_r_servo = control.minreal(control.ss2tf(with_servo[1, 0]), verbose=False)
    return LinearAnalysis(
        paper_form=model.paper_form,
        hull=hull,
        with_servo=with_servo,
        nomoto=_nomoto_from_tf(tf_r),
        nomoto_servo=_nomoto_from_tf(tf_r_servo, model.rudder_time_constant),
        tf_r=tf_r,
        tf_psi=tf_psi,
        rudder_time_constant=model.rudder_time_constant,
        plant=plant,
    )
