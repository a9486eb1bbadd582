"""First-order sliding-mode heading controller (chattering baseline).

::

    x       = lam e + e_dot
    delta_c = U_eq - sigma k s(x / phi)

with the switching function ``s`` = ``sign`` (pure SMC), ``sat`` or ``tanh``
(boundary layer of width ``phi``, rad/s). ``U_eq`` as for the super-twisting law
(the nominal model at the measured speed). ``schedule = "none"`` gives ``sigma = 1``:
``k`` is a rudder amplitude (rad) whatever the speed; ``"speed"`` gives
``sigma = C3h_design / C3h(U)`` (:mod:`toolbox.control.schedule`): the switching term is the
yaw acceleration ``k C3h_design`` (rad/s^2) divided by the model's rudder effectiveness at
the measured speed, as ``U_eq`` divides its acceleration, and ``k`` is the rudder
amplitude at the design speed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from toolbox.config_io import require
from toolbox.control.base import (
    Array,
    Measurement,
    NominalModel,
    Reference,
    batch_step,
    check_gain_matrix,
    equivalent_control,
    tracking_errors,
)
from toolbox.control.gains import GainSpec, names_of
from toolbox.control.schedule import check_design, scheduled
from toolbox.ops.numeric import NUMPY, Ops

SWITCHING = ("sign", "sat", "tanh")
#: The one default switching function (the law's and ``[controller.fosmc]``'s).
DEFAULT_SWITCHING = "sat"

#: The gains of the first-order SMC, in column order.
FOSMC_GAINS = (
    GainSpec("lam", "1/s", 0.5, (0.05, 3.0), True, "sliding-surface slope"),
    GainSpec("k", "rad", 0.3, (0.01, 1.0), True, "switching gain (rudder amplitude)"),
    GainSpec("phi", "rad/s", 0.05, (0.005, 1.0), True, "boundary-layer width"),
)


@dataclass(frozen=True)
class FirstOrderSMC:
    """First-order SMC law; gains ``(lam, k, phi)``; ``phi`` is unused with ``sign``.

    Parameters
    ----------
    nominal : NominalModel
        C1h, C2h, C3h at the measured speed (U_eq and the schedule).
    delta_max : float
        Rudder saturation, rad.
    dt : float
        Controller sample period, s.
    use_beta : bool
        Use the measured sideslip in U_eq.
    switching : {"sign", "sat", "tanh"}
        Switching function.
    schedule : {"none", "speed"}
        ``speed``: the switching term times ``C3h_design / C3h(U)``.
    design_C3h : float, optional
        ``C3h_design``, the nominal rudder effectiveness at the design speed, 1/s^2
        (``schedule = "speed"``).
    """

    nominal: NominalModel
    delta_max: float
    dt: float = 0.01
    use_beta: bool = True
    switching: str = DEFAULT_SWITCHING
    schedule: str = "none"
    design_C3h: float | None = None

    name = "fosmc"
    gain_specs = FOSMC_GAINS
    gain_names = names_of(FOSMC_GAINS)
    n_states = 0

    def __post_init__(self) -> None:
        require(
            self.switching in SWITCHING,
            "controller.fosmc.switching",
            self.switching,
            ", ".join(SWITCHING),
        )
        check_design(self.name, self.schedule, self.design_C3h)

    def check_gains(self, gains: ArrayLike) -> Array:
        """Gains as (B, 3); all finite and > 0."""
        return check_gain_matrix(gains, self.gain_specs, self.name)

    def control(
        self, g: Sequence[Any], z0: Any, meas: Measurement, ref: Reference, ops: Ops = NUMPY
    ) -> tuple[Any, Any, dict[str, Any]]:
        """The law for gain columns ``g = (lam, k, phi)``; stateless (``z0`` passes through)."""
        lam, k, phi = g[0], g[1], g[2]
        e, e_dot = tracking_errors(meas, ref, ops)
        x = lam * e + e_dot
        u_eq = equivalent_control(self.nominal, lam, e_dot, meas, ref, self.use_beta)
        if self.switching == "sign":
            switch = ops.sign(x)
        elif self.switching == "sat":
            switch = ops.clip(x / phi, -1.0, 1.0)
        else:
            switch = ops.tanh(x / phi)
        u_sw = scheduled(self.name, -k * switch, self.nominal, self.design_C3h, self.schedule)
        aux = {"e": e, "e_dot": e_dot, "x": x, "nu": 0.0, "u_eq": u_eq, "u_st": u_sw}
        return u_eq + u_sw, z0, aux

    def step(
        self, gains: Array, z: Array, meas: Measurement, ref: Reference
    ) -> tuple[Array, Array, dict[str, Array]]:
        """One controller sample for a batch (shapes in :mod:`toolbox.control.base`)."""
        return batch_step(self, gains, z, meas, ref)
