"""What every heading controller shares: the nominal model and the law protocol.

A *law* is a frozen dataclass holding the controller's settings (nominal model,
rudder limit, sample period). Its ``step`` is a pure, batch-first function::

    delta_c, z_next, aux = law.step(gains, z, meas, ref)

    gains : (B, G)  one row of gains per candidate (``law.gain_names``)
    z     : (B, S)  internal controller state (integrators); ``law.initial_state(B)``
    meas  : Measurement of (B,) arrays  psi (rad), r (rad/s), beta (rad)
    ref   : Reference of scalars or (B,) arrays psi_d, psi_d_dot, psi_d_ddot
    delta_c : (B,) commanded rudder before saturation, rad
    aux   : dict of (B,) arrays (e, e_dot, x, u_eq, u_st) for logging and metrics

The batch form serves tuning (many candidates per call);
:class:`toolbox.sim.controller.HeadingController` wraps the same function for
one vehicle inside any external simulation loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.arrays import real_array
from toolbox.control.gains import GainSpec, HasGains, check_gain_range, names_of
from toolbox.errors import ConfigError
from toolbox.ops.numeric import NUMPY, Ops, ssa_numpy
from toolbox.plant.model import PaperForm

Array = NDArray[np.float64]
#: A signal the laws read: a numpy array (the batch path, shape (B,) or scalar) or a
#: CasADi symbol (the symbolic derivation and the compiled kernel), one law for both.
Signal = Any


class Measurement(NamedTuple):
    """Measured heading psi (rad), yaw rate r (rad/s) and sideslip beta (rad)."""

    psi: Signal
    r: Signal
    beta: Signal


class Reference(NamedTuple):
    """Desired heading psi_d (rad) and its first two derivatives."""

    psi_d: Signal
    psi_d_dot: Signal
    psi_d_ddot: Signal


@dataclass(frozen=True)
class NominalModel:
    """The controller's model ``r_dot = C1h r + C2h beta + C3h delta`` (eq. 6 without f, d).

    The fields are floats; arrays of shape (B,) (one model per candidate) or
    CasADi symbols (run-time kernel inputs) are accepted too, and only a float
    ``C3h`` is checked.
    """

    C1h: float
    C2h: float
    C3h: float

    def __post_init__(self) -> None:
        if isinstance(self.C3h, (int, float)) and not self.C3h > 0.0:
            raise ConfigError(f"nominal C3h = {self.C3h!r} must be > 0 (Statement 2)")

    @classmethod
    def from_paper_form(
        cls, form: PaperForm, scale: tuple[float, float, float] = (1, 1, 1)
    ) -> NominalModel:
        """Nominal model from the linearisation, each coefficient times ``scale``."""
        return cls(form.C1 * scale[0], form.C2 * scale[1], form.C3 * scale[2])


#: Smallest signed angle, rad, in [-pi, pi) (numpy).
ssa = ssa_numpy


def tracking_errors(meas: Measurement, ref: Reference, ops: Ops = NUMPY) -> tuple[Any, Any]:
    """``e = ssa(psi - psi_d)`` and ``e_dot = r - psi_d_dot`` (eqs. 9-10)."""
    return ops.ssa(meas.psi - ref.psi_d), meas.r - ref.psi_d_dot


def equivalent_control(
    nominal: NominalModel, lam: Any, e_dot: Any, meas: Measurement, ref: Reference, use_beta: bool
) -> Any:
    """``U_eq = (psi_d_ddot - lam e_dot - C1h r - C2h beta) / C3h``, rad (SPEC section 2)."""
    acc = ref.psi_d_ddot - lam * e_dot - nominal.C1h * meas.r
    if use_beta:
        acc = acc - nominal.C2h * meas.beta
    return acc / nominal.C3h


def conditional_integration(
    state: Any,
    rate: Any,
    gain_sign: Any,
    delta_c: Any,
    delta_max: float,
    dt: float,
    enabled: bool,
    ops: Ops = NUMPY,
) -> Any:
    """Euler step of an integrator, frozen while it would drive a saturated command deeper.

    ``gain_sign`` is the sign with which the integrator enters ``delta_c``.
    """
    if not enabled:
        return state + dt * rate
    saturated = ops.fabs(delta_c) > delta_max
    deeper = ops.sign(gain_sign * rate) == ops.sign(delta_c)
    return state + dt * rate * ops.where(ops.logic_and(saturated, deeper), 0.0, 1.0)


def batch_step(
    law: HeadingLaw, gains: Array, z: Array, meas: Measurement, ref: Reference
) -> tuple[Array, Array, dict[str, Array]]:
    """``law.step`` on numpy batches: gains (B, G), state (B, S) -> (delta_c, z_next, aux).

    Calls the law's backend-independent ``control`` with the gain columns and the
    state column; logged signals come back as (B,) arrays (scalars such as PID's
    ``x = 0`` are broadcast).
    """
    z0 = z[:, 0] if law.n_states else None
    delta_c, z_next, aux = law.control(gains.T, z0, meas, ref)
    z_out = z_next[:, None] if law.n_states else z
    full = {k: v if isinstance(v, np.ndarray) else np.full_like(delta_c, v) for k, v in aux.items()}
    return delta_c, z_out, full


class HeadingLaw(Protocol):
    """Protocol of a batch heading-control law (see the module docstring)."""

    @property
    def name(self) -> str: ...

    @property
    def gain_specs(self) -> tuple[GainSpec, ...]: ...

    @property
    def gain_names(self) -> tuple[str, ...]: ...

    @property
    def n_states(self) -> int: ...

    @property
    def dt(self) -> float: ...

    @property
    def delta_max(self) -> float: ...

    def step(
        self, gains: Array, z: Array, meas: Measurement, ref: Reference
    ) -> tuple[Array, Array, dict[str, Array]]: ...

    def check_gains(self, gains: ArrayLike) -> Array: ...

    def control(
        self, g: Any, z0: Any, meas: Measurement, ref: Reference, ops: Ops = ...
    ) -> tuple[Any, Any, dict[str, Any]]: ...


def initial_state(law: HeadingLaw, batch: int) -> Array:
    """Zero controller state of shape (batch, law.n_states)."""
    return np.zeros((batch, law.n_states))


def check_gain_matrix(gains: ArrayLike, specs: tuple[GainSpec, ...], law_name: str) -> Array:
    """Validate gains of shape (G,) or (B, G): right length, finite, right sign.

    A gain with ``strictly_positive`` must be > 0; otherwise it must be >= 0.
    """
    names = names_of(specs)
    positive = tuple(s.strictly_positive for s in specs)
    g = np.atleast_2d(real_array(gains, f"{law_name} gains ({', '.join(names)})"))
    if g.ndim != 2 or g.shape[1] != len(names):
        raise ConfigError(
            f"{law_name} takes {len(names)} gains ({', '.join(names)}), got {g.shape[-1]}"
        )
    for i, (name, strict) in enumerate(zip(names, positive, strict=True)):
        col = g[:, i]
        ok = np.isfinite(col) & ((col > 0) if strict else (col >= 0))
        if not ok.all():
            bad = float(col[~ok][0])
            rule = "> 0" if strict else ">= 0"
            raise ConfigError(f"{law_name} gain {name} = {bad!r} must be finite and {rule}")
    return g


def check_gain_row(law: HasGains, values: Any, where: str) -> Array:
    """One row of gains of ``law`` (a class or an instance): the law's rule (count,
    finite, sign; :func:`check_gain_matrix`) and each gain within its range
    (:func:`~toolbox.control.gains.check_gain_range`); shape (G,). Errors are one line
    prefixed with ``where``."""
    try:
        g = check_gain_matrix(values, law.gain_specs, law.name)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    if g.shape[0] != 1:
        raise ConfigError(f"{where}: one set of {law.name} gains, got {g.shape[0]} rows")
    check_gain_range(law, g[0], where)
    return g[0]
