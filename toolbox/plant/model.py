"""Nonlinear REMUS 100 sway-yaw model with rudder servo (SPEC section 1).

States, in this order (batch-first arrays of shape ``(B, 4)``):

=====  ==========================  =======
index  symbol                      unit
=====  ==========================  =======
0      ``v``  sway velocity        m/s
1      ``r``  yaw rate             rad/s
2      ``psi`` heading             rad
3      ``delta`` actual rudder     rad
=====  ==========================  =======

Input: commanded rudder ``delta_c`` (rad). Equations of motion (x_g = 0)::

    (m - Yvdot) v_dot - Yrdot r_dot = Yvv v|v| + Yrr r|r| + Yuv U v + (Yur - m) U r + Y_d U^2 delta
    -Nvdot v_dot + (Izz - Nrdot) r_dot = Nvv v|v| + Nrr r|r| + Nuv U v + Nur U r + N_d U^2 delta
                                         + (Izz - Nrdot) d(t)
    psi_dot   = r
    delta_dot = clip((sat(delta_c, delta_max) - delta) / T_delta, -rate_max, rate_max)

with ``Y_d = -Yuu_delta``, ``N_d = -Nuu_delta`` (rudder sign flipped so that a
positive rudder gives a positive yaw acceleration). A constant current enters
through the relative sway velocity ``v_r = v - V_c sin(beta_c - psi)`` in the
hydrodynamic (damping and lift) terms; inertia acts on ``v``.

:func:`rhs` (and :func:`rk4` on it) is written once against an operation bundle
(:class:`~toolbox.ops.numeric.Ops`), so the same code evaluates numpy arrays and
CasADi symbols: one source of truth for the numpy simulator, the compiled kernel,
the linearisation, the python-control system and the symbolic stability checks.
It reads the plant's numbers from :class:`~toolbox.plant.parameters.PlantParameters`
(:attr:`SwayYawModel.parameters`), which may also hold one plant per candidate or
the compiled kernel's run-time inputs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.config_io import require_finite, require_real
from toolbox.errors import ConfigError
from toolbox.ops.numeric import NUMPY, Ops
from toolbox.plant.coefficients import Coefficients, load_coefficients
from toolbox.plant.parameters import PlantParameters, hull_products
from toolbox.plant.params import PlantSettings

Array = NDArray[np.float64]
STATE_NAMES: tuple[str, ...] = ("v", "r", "psi", "delta")
#: ``(v, r, psi, delta)`` (or their rates), one entry per state, any backend.
PlantState = tuple[Any, Any, Any, Any]


@dataclass(frozen=True)
class PaperForm:
    """The paper's yaw channel ``r_dot = C1 r + C2 beta + C3 delta + f + d`` (eq. 6).

    ``beta = v / U``; the sideslip obeys ``beta_dot = a_bb beta + a_br r + b_b delta``
    (SPEC section 1.1). Units: C1 1/s, C2 1/s^2, C3 1/s^2, a_bb 1/s, a_br -, b_b 1/s.
    """

    C1: float
    C2: float
    C3: float
    a_bb: float
    a_br: float
    b_b: float


@dataclass(frozen=True)
class SwayYawModel:
    """Sway-yaw plant at a frozen surge speed, with rudder servo.

    Parameters
    ----------
    coefficients : Coefficients
        Hydrodynamic coefficient set.
    speed : float
        Surge speed U, m/s.
    rudder_time_constant : float
        Servo time constant T_delta, s.
    delta_max : float
        Rudder saturation, rad.
    rate_max : float
        Rudder rate limit, rad/s (``inf`` = off).
    current_speed : float
        Current speed V_c, m/s.
    current_direction : float
        Current direction beta_c (towards), rad.
    """

    coefficients: Coefficients
    speed: float = 1.5
    rudder_time_constant: float = 0.1
    delta_max: float = math.radians(15.0)
    rate_max: float = math.inf
    current_speed: float = 0.0
    current_direction: float = 0.0

    def __post_init__(self) -> None:
        """The ranges of ``[plant]`` (:class:`~toolbox.plant.params.PlantSettings`), one
        line naming the culprit otherwise."""
        if not isinstance(self.coefficients, Coefficients):
            raise ConfigError(
                f"SwayYawModel: coefficients = {self.coefficients!r:.40} must be a Coefficients "
                "(toolbox.plant.coefficients.load_coefficients(name_or_path))"
            )
        for key in ("speed", "rudder_time_constant", "delta_max", "current_speed"):
            require_finite("SwayYawModel", key, getattr(self, key))
        require_real("SwayYawModel", "rate_max", self.rate_max, 0.0, open_low=True)
        require_finite("SwayYawModel", "current_direction", self.current_direction)
        try:
            PlantSettings(
                speed=self.speed,
                rudder_time_constant=self.rudder_time_constant,
                rudder_max_deg=math.degrees(self.delta_max),
                rudder_rate_max_deg_s=math.degrees(self.rate_max),
                current_speed=self.current_speed,
            )
        except ConfigError as exc:
            raise ConfigError(f"SwayYawModel: {exc}") from None

    @classmethod
    def from_settings(
        cls, s: PlantSettings, coefficients: Coefficients | None = None
    ) -> SwayYawModel:
        """Build the model from a ``[plant]`` config section."""
        if not isinstance(s, PlantSettings):
            raise ConfigError(f"from_settings: s = {s!r:.40} must be a PlantSettings (cfg.plant)")
        return cls(
            coefficients=coefficients or load_coefficients(s.coefficients),
            speed=s.speed,
            rudder_time_constant=s.rudder_time_constant,
            delta_max=s.delta_max,
            rate_max=s.rate_max,
            current_speed=s.current_speed,
            current_direction=math.radians(s.current_direction_deg),
        )

    # ----------------------------------------------------------------- linear parts
    @cached_property
    def mass_matrix(self) -> Array:
        """M (2x2): rigid-body plus added mass of the sway-yaw pair."""
        c = self.coefficients
        return np.array([[c.m - c.Yvdot, -c.Yrdot], [-c.Nvdot, c.Izz - c.Nrdot]])

    @cached_property
    def mass_inverse(self) -> Array:
        """M^-1 (2x2)."""
        return np.asarray(np.linalg.inv(self.mass_matrix), dtype=np.float64)

    @cached_property
    def linear_forces(self) -> tuple[Array, Array]:
        """(A0 (2x2), B0 (2,)): the linear force terms ``[Y; N] = A0 [v; r] + B0 delta``."""
        p = self.parameters
        A0 = np.array([[p.Yuv_U, p.Yur_m_U], [p.Nuv_U, p.Nur_U]])
        B0 = np.array([-p.Yuu_delta_U2, -p.Nuu_delta_U2])
        return A0, B0

    @cached_property
    def linear_accelerations(self) -> tuple[Array, Array]:
        """(A (2x2), B (2,)) with ``[v_dot; r_dot] = A [v; r] + B delta + ...``."""
        A0, B0 = self.linear_forces
        return self.mass_inverse @ A0, self.mass_inverse @ B0

    @cached_property
    def paper_form(self) -> PaperForm:
        """C1, C2, C3 and the sideslip row, computed from the coefficients (SPEC 1.1)."""
        A, B = self.linear_accelerations
        U = self.speed
        return PaperForm(
            C1=float(A[1, 1]),
            C2=float(U * A[1, 0]),
            C3=float(B[1]),
            a_bb=float(A[0, 0]),
            a_br=float(A[0, 1] / U),
            b_b=float(B[0] / U),
        )

    @cached_property
    def parameters(self) -> PlantParameters:
        """The numbers :func:`rhs` reads, as Python floats (see :class:`PlantParameters`)."""
        c, U = self.coefficients, self.speed
        (m00, m01), (m10, m11) = self.mass_inverse.tolist()
        limited, drift = not math.isinf(self.rate_max), bool(self.current_speed)
        return PlantParameters(
            **hull_products(asdict(c), U), Izz_Nrdot=c.Izz - c.Nrdot,
            m00=m00, m01=m01, m10=m10, m11=m11, speed=U,
            rudder_time_constant=self.rudder_time_constant, delta_max=self.delta_max,
            rate_max=self.rate_max if limited else None,
            current_speed=self.current_speed if drift else None,
            current_direction=self.current_direction,
        )  # fmt: skip

    def check_rudder_sign(self) -> None:
        """Raise :class:`ConfigError` unless a positive rudder turns the vehicle to positive
        yaw (the toolbox's sign convention: ``C3 > 0``; ``C3`` grows as ``U^2``, so its sign
        is the coefficients', whatever the speed)."""
        C3 = self.paper_form.C3
        if not C3 > 0:
            raise ConfigError(
                f"coefficients '{self.coefficients.name}' at U = {self.speed:g} m/s: the "
                f"rudder's yaw gain C3 = {C3:.4g} must be > 0 (a positive rudder turns the "
                "vehicle to positive yaw; check the signs of Nuu_delta and Yuu_delta)"
            )

    # ----------------------------------------------------------------- batch numpy
    def derivatives(self, x: Array, delta_c: Array, d: Array | float) -> Array:
        """State derivatives for a batch: :func:`rhs` on the columns of ``x``.

        Parameters
        ----------
        x : ndarray, shape (B, 4)
            States ``[v, r, psi, delta]``.
        delta_c : ndarray, shape (B,)
            Commanded rudder, rad (saturated here to ``delta_max``).
        d : ndarray, shape (B,) or float
            Yaw-acceleration disturbance, rad/s^2.

        Returns
        -------
        ndarray, shape (B, 4)
            ``[v_dot, r_dot, psi_dot, delta_dot]``.
        """
        return np.stack(rhs(self, tuple(x.T), delta_c, d), axis=1)


def rhs(
    model: SwayYawModel | PlantParameters,
    x: Sequence[Any],
    delta_c: Any,
    d: Any,
    ops: Ops = NUMPY,
) -> PlantState:
    """The plant's right-hand side ``x_dot = F(x, delta_c, d)`` (module equations).

    The one definition used by the numpy simulator, the compiled kernel, the
    symbolic analysis and the python-control system.

    Parameters
    ----------
    model : SwayYawModel or PlantParameters
        The plant, or its parameters (one plant per candidate, or symbols).
    x : sequence of 4
        ``(v, r, psi, delta)`` in m/s, rad/s, rad, rad: numpy arrays of shape (B,),
        scalars, or CasADi symbols (with ``ops``).
    delta_c : like ``x[0]``
        Commanded rudder, rad; saturated here to ``+-delta_max``.
    d : like ``x[0]`` or float
        Yaw-acceleration disturbance, rad/s^2.
    ops : Ops
        Operation bundle of the backend.

    Returns
    -------
    tuple of 4
        ``(v_dot, r_dot, psi_dot, delta_dot)``.
    """
    p = model.parameters if isinstance(model, SwayYawModel) else model
    v, r, psi, delta = x
    if p.current_speed is not None:
        v_r = v - p.current_speed * ops.sin(p.current_direction - psi)
    else:
        v_r = v
    v_dot, r_dot = p.hull_accelerations(v_r, r, delta, d, ops)
    delta_c_sat = ops.clip(delta_c, -p.delta_max, p.delta_max)
    return v_dot, r_dot, r, p.servo_rate(delta, delta_c_sat, ops)


def rk4(
    model: SwayYawModel | PlantParameters,
    x: Sequence[Any],
    delta_c: Any,
    d: tuple[Any, Any, Any],
    dt: Any,
    ops: Ops = NUMPY,
) -> PlantState:
    """One classical Runge-Kutta step of :func:`rhs`, ``delta_c`` held (zero-order hold).

    ``x`` and ``delta_c`` as for :func:`rhs`; ``d = (d0, d_mid, d1)`` is the
    disturbance at t, t + dt/2 and t + dt (rad/s^2); ``dt`` the step, s (a float,
    or a CasADi symbol with ``ops``).
    Returns the state ``(v, r, psi, delta)`` at t + dt.
    """
    d0, d_mid, d1 = d

    def shift(k: PlantState, h: float) -> PlantState:
        a, b, c, e = (xi + h * ki for xi, ki in zip(x, k, strict=True))
        return a, b, c, e

    k1 = rhs(model, x, delta_c, d0, ops)
    k2 = rhs(model, shift(k1, 0.5 * dt), delta_c, d_mid, ops)
    k3 = rhs(model, shift(k2, 0.5 * dt), delta_c, d_mid, ops)
    k4 = rhs(model, shift(k3, dt), delta_c, d1, ops)
    v, r, psi, delta = (
        xi + (dt / 6.0) * (a + 2.0 * b + 2.0 * c + e)
        for xi, a, b, c, e in zip(x, k1, k2, k3, k4, strict=True)
    )
    return v, r, psi, delta


def rk4_step(
    model: SwayYawModel, x: Array, delta_c: Array, d0: Any, d_mid: Any, d1: Any, dt: float
) -> Array:
    """:func:`rk4` for a batch of states ``x`` (B, 4); returns the next states (B, 4)."""
    return np.stack(rk4(model, tuple(x.T), delta_c, (d0, d_mid, d1), dt), axis=1)
