"""What a single-vehicle controller carries from one sample to the next, and its last command."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from toolbox.config_io import require_finite
from toolbox.control.base import Array, HeadingLaw
from toolbox.errors import ConfigError


@dataclass(frozen=True)
class ControllerState:
    """Everything a :class:`HeadingController` carries from one sample to the next.

    Attributes
    ----------
    integrators : tuple of float
        The law's states, ``law.n_states`` of them: super-twisting ``nu`` (rad),
        PID's integral of the heading error (rad s); none for first-order SMC.
    previous_command : float
        The last output (after the actuator, if any), rad; the rate limit's start
        and the command a bad sample holds.
    time : float or None
        Time of the last sample, s, once a call has given a timestamp.
    """

    integrators: tuple[float, ...] = ()
    previous_command: float = 0.0
    time: float | None = None


class Command(NamedTuple):
    """The command of the last sample, rad: ``raw`` from the law, ``limited`` after the
    actuator's command-side limits (equal to ``raw`` without one); ``held`` when the
    sample was bad: ``limited`` is then the previous output and ``raw`` the law's
    command of the last good sample (as the exported C's ``<prefix>_raw``)."""

    raw: float
    limited: float
    held: bool = False


def checked_state(state: ControllerState, law: HeadingLaw) -> tuple[Array, float, float | None]:
    """``(integrators (1, S), previous_command, time)`` of ``state`` for ``law``.

    Raises
    ------
    ConfigError
        Not a :class:`ControllerState`, the wrong number of integrators for this
        law, or a value that is not finite.
    """
    if not isinstance(state, ControllerState):
        raise ConfigError(f"set_state takes a ControllerState, got {type(state).__name__}")
    n = law.n_states
    if len(state.integrators) != n:
        raise ConfigError(
            f"set_state: {law.name} has {n} integrator(s), got {len(state.integrators)}"
        )
    values = {f"integrators[{i}]": v for i, v in enumerate(state.integrators)}
    values["previous_command"] = state.previous_command
    if state.time is not None:
        values["time"] = state.time
    for name, value in values.items():
        require_finite("set_state", name, value)
    limit = law.delta_max
    if abs(state.previous_command) > limit:  # a command the law can never give
        raise ConfigError(
            f"set_state: previous_command = {state.previous_command!r} rad is beyond the "
            f"law's rudder limit delta_max = {limit!r} rad"
        )
    z = np.array([state.integrators], dtype=float).reshape(1, n)
    time = None if state.time is None else float(state.time)
    return z, float(state.previous_command), time
