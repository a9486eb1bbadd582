"""Speed gain scheduling and model feed-forward from the controller's nominal model.

The nominal model ``r_dot = C1h r + C2h beta + C3h delta``
(:class:`~toolbox.control.base.NominalModel`) is the one the super-twisting law's
equivalent control uses: the linearisation at the measured speed ``U`` (``C1h ~ U``,
``C2h, C3h ~ U^2``, times ``[controller] nominal_scale``). The baselines can use it
the same way:

* **speed schedule** (``schedule = "speed"``): a term in rudder units is multiplied by
  ``sigma = C3h_design / C3h(U)``, ``C3h_design`` the nominal rudder effectiveness at
  the design speed ``U_design`` (``[controller] design_speed``). Equivalently the term
  is a commanded yaw acceleration ``C3h_design (...)`` divided by ``C3h(U)``; on the
  speed-scaled model ``sigma = (U_design / U)^2``. At ``U = U_design``, ``sigma = 1``
  exactly (``x / x``), so the scheduled law reproduces the unscheduled one bit for bit.
* **feed-forward** (PID, ``feedforward``): ``reference`` adds the reference's yaw
  acceleration through the model, ``psi_d_ddot / C3h``; ``model`` also cancels the
  model's damping on the measured state, ``(psi_d_ddot - C1h r - C2h beta) / C3h``
  (``C2h beta`` only when the sideslip is measured, ``use_beta``): the super-twisting
  law's equivalent control without its ``lam e_dot`` term, i.e. the same information.

Both use arithmetic alone (``+ - * /``), so numpy arrays, floats and CasADi symbols
all pass through: the numpy simulator, the compiled kernel, the symbolic layer and the
step API evaluate the same expressions.
"""

from __future__ import annotations

from typing import Any

from toolbox.config_io import require
from toolbox.control.base import Measurement, NominalModel, Reference
from toolbox.errors import ConfigError

#: ``schedule`` values: ``none`` (gains act on the rudder directly) or ``speed``.
SCHEDULES: tuple[str, ...] = ("none", "speed")
#: PID ``feedforward`` values (module docstring).
FEEDFORWARDS: tuple[str, ...] = ("none", "reference", "model")


def check_schedule(law: str, schedule: str) -> None:
    """A one-line error for a ``schedule`` of law ``law`` not in :data:`SCHEDULES`."""
    require(schedule in SCHEDULES, f"controller.{law}.schedule", schedule, ", ".join(SCHEDULES))


def check_design(law: str, schedule: str, design_C3h: Any) -> None:
    """One-line errors for a bad ``schedule`` or ``C3h_design`` (1/s^2) of law ``law``."""
    check_schedule(law, schedule)
    key = f"controller.{law}"
    if schedule == "speed":
        if design_C3h is None:
            raise ConfigError(
                f"{key}: schedule = 'speed' needs C3h_design, the model's C3h at the design "
                "speed (1/s^2)"
            )
        if isinstance(design_C3h, (int, float)) and not design_C3h > 0.0:
            raise ConfigError(f"{key}: C3h_design = {design_C3h!r} must be > 0 (1/s^2)")


def check_feedforward(law: str, mode: str) -> None:
    """A one-line error for a ``feedforward`` of law ``law`` not in :data:`FEEDFORWARDS`."""
    require(mode in FEEDFORWARDS, f"controller.{law}.feedforward", mode, ", ".join(FEEDFORWARDS))


def model_of(law: str, nominal: NominalModel | None) -> NominalModel:
    """The nominal model a scheduled or fed-forward law reads; a one-line error without one."""
    if nominal is None:
        raise ConfigError(
            f"controller {law}: the speed schedule and the feed-forward need a nominal model "
            "(C1h, C2h, C3h)"
        )
    return nominal


def scheduled(
    law: str, term: Any, nominal: NominalModel | None, design_C3h: Any, schedule: str
) -> Any:
    """``term`` (rad of rudder at the design speed) scheduled to the measured speed:
    ``(C3h_design / C3h(U)) term`` with ``schedule = "speed"``, ``term`` itself with ``none``."""
    if schedule == "none":
        return term
    return (design_C3h / model_of(law, nominal).C3h) * term


def feedforward_rudder(
    law: str,
    nominal: NominalModel | None,
    meas: Measurement,
    ref: Reference,
    mode: str,
    use_beta: bool,
) -> Any:
    """The model-based feed-forward rudder, rad (``None`` for ``mode = "none"``).

    ``reference``: ``psi_d_ddot / C3h``; ``model``: ``(psi_d_ddot - C1h r - C2h beta) / C3h``
    (``C2h beta`` with ``use_beta``).
    """
    if mode == "none":
        return None
    model = model_of(law, nominal)
    if mode == "reference":
        return ref.psi_d_ddot / model.C3h
    acc = ref.psi_d_ddot - model.C1h * meas.r
    if use_beta:
        acc = acc - model.C2h * meas.beta
    return acc / model.C3h
