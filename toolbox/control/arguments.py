"""The step API's front door: arguments of the right type and shape, or a one-line error.

A wrong type or shape (a string for a heading, an array of three for one sample,
gains that are not numbers, an actuator that is a float) is a programming error:
:class:`~toolbox.errors.ConfigError` naming the argument, before anything
changes. A *value* that is a number but not a usable measurement (NaN, inf, out of
range) is a run-time fault instead, which the controller rides through
(:mod:`toolbox.sim.controller`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from numpy.typing import ArrayLike

from toolbox.arrays import describe as describe  # re-exported
from toolbox.arrays import real_number as real_number
from toolbox.config_io import require
from toolbox.control.base import Array, HeadingLaw, real_array
from toolbox.control.fosmc import DEFAULT_SWITCHING, SWITCHING
from toolbox.control.gains import check_gain_range, gains_to_array
from toolbox.control.sosmc import DISCRETISATIONS
from toolbox.errors import ConfigError

#: Relative tolerance on a call's sample period (``dt=`` or the step between timestamps).
PERIOD_RTOL = 1e-6


def one_row(law: HeadingLaw, gains: ArrayLike | Mapping[str, Any], owner: str) -> Array:
    """One row of gains (1, G) for ``law``: numbers, the law's rule, the gain range.

    Raises
    ------
    ConfigError
        Not numbers, the wrong count, a batch of more than one row, a gain the
        law refuses or outside ``[GAIN_MIN, GAIN_MAX]``.
    """
    if isinstance(gains, Mapping):
        try:
            values = gains_to_array(law, gains)
        except ConfigError as exc:
            raise ConfigError(f"{owner}: {exc}") from None
    else:
        values = real_array(gains, f"{owner}: gains ({', '.join(law.gain_names)})")
    try:
        g = law.check_gains(values)
    except ConfigError as exc:
        raise ConfigError(f"{owner}: {exc}") from None
    if g.shape[0] != 1:
        raise ConfigError(
            f"{owner} takes one set of {law.name} gains, got a batch of {g.shape[0]} "
            "rows (simulate batches with toolbox.sim)"
        )
    check_gain_range(law, g[0], owner)
    return g


def optional_instance(owner: str, key: str, value: Any, cls: type) -> Any:
    """``value`` if it is ``None`` or a ``cls``; a one-line :class:`ConfigError` otherwise."""
    if value is not None and not isinstance(value, cls):
        raise ConfigError(f"{owner}: {key} = {describe(value)} must be a {cls.__name__} (or None)")
    return value


def check_options(
    kind: str, use_beta: Any, anti_windup: Any, discretisation: Any, switching: Any
) -> tuple[str, str]:
    """The law options of :meth:`HeadingController.from_nominal`, or a one-line error.

    ``discretisation`` is the super-twisting law's and ``switching`` the first-order
    SMC's: given to another law it is refused, not ignored. ``None`` is the default
    (``"explicit"``, :data:`~toolbox.control.fosmc.DEFAULT_SWITCHING`).

    Returns
    -------
    discretisation, switching : str
        The options with their defaults filled in.
    """
    for key, value in (("use_beta", use_beta), ("anti_windup", anti_windup)):
        if not isinstance(value, bool):
            raise ConfigError(f"from_nominal: {key} = {describe(value)} must be True or False")
    resolved = []
    for key, value, allowed, owner, default in (
        ("discretisation", discretisation, DISCRETISATIONS, "sosmc", "explicit"),
        ("switching", switching, SWITCHING, "fosmc", DEFAULT_SWITCHING),
    ):
        if value is None:
            resolved.append(default)
            continue
        if kind != owner:
            raise ConfigError(
                f"from_nominal: {key} = {describe(value)} is an option of {owner}, not of {kind}"
            )
        ok = isinstance(value, str) and value in allowed
        require(ok, f"from_nominal: {key}", value, ", ".join(allowed))
        resolved.append(value)
    return resolved[0], resolved[1]


def check_period(owner: str, dt: Any, expected: float) -> None:
    """Refuse a call's period ``dt`` (s) unless it is ``expected`` (within :data:`PERIOD_RTOL`)."""
    if dt is None:
        return
    value = real_number(owner, "dt", dt, "s")
    if not math.isclose(value, expected, rel_tol=PERIOD_RTOL):
        raise ConfigError(f"{owner}: dt = {dt!r} s, but this runs at dt = {expected!r} s")
