"""Range checks of the settings dataclasses, each a one-line :class:`ConfigError`.

The ``__post_init__`` of every frozen settings dataclass calls these, so a value
out of range reads ``owner: key = value is out of range (allowed: ...)`` whether
it came from a TOML file, the command line or Python.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from toolbox.errors import ConfigError


def require(cond: bool, key: str, value: Any, allowed: str) -> None:
    """Raise a one-line :class:`ConfigError` unless ``cond`` holds."""
    if not cond:
        if isinstance(value, float) and math.isnan(value):
            value = "nan"
        raise ConfigError(f"{key} = {value!r} is out of range (allowed: {allowed})")


#: Largest seed: TOML's (and MCAP metadata's) largest integer, so that a run's
#: recorded config reads back with any TOML reader.
SEED_MAX = 2**63 - 1


def require_seed(key: str, value: Any) -> None:
    """:func:`require` that ``value`` is an integer seed in ``[0, SEED_MAX]``."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    require(ok and 0 <= int(value) <= SEED_MAX, key, value, "integer 0 <= seed <= 2**63 - 1")


def require_int(owner: str, key: str, value: Any, low: int) -> None:
    """:func:`require` that ``value`` is an integer ``>= low`` (``owner: key = ...``)."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool) and int(value) >= low
    require(ok, f"{owner}: {key}", value, f"integer >= {low}")


def require_real(
    owner: str, key: str, value: Any, low: float, high: float = math.inf, open_low: bool = False
) -> None:
    """:func:`require` that ``value`` is a real number in ``[low, high]`` (``(low, high]``
    with ``open_low``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    ok = ok and (value > low if open_low else value >= low) and value <= high
    require(ok, f"{owner}: {key}", value, f"{'(' if open_low else '['}{low}, {high}]")


def require_finite(owner: str, key: str, value: Any) -> None:
    """:func:`require` that ``value`` is a finite real number (``owner: key = ...``)."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, bool)
    require(ok and math.isfinite(value), f"{owner}: {key}", value, "a finite number")


def require_interval(key: str, value: Any, strict: bool) -> None:
    """:func:`require` that ``value`` is a finite ``(low, high)`` with ``0 < low <= high``
    (``0 <= low`` unless ``strict``): the ranges of plant factors and speeds that
    ``[uncertainty]`` and ``[campaign]`` draw from."""
    ok = (
        isinstance(value, (tuple, list))
        and len(value) == 2
        and all(isinstance(v, numbers.Real) and math.isfinite(v) for v in value)
        and (value[0] > 0 if strict else value[0] >= 0)
        and value[0] <= value[1]
    )
    rule = "0 < low" if strict else "0 <= low"
    require(ok, key, list(value), f"finite [low, high] with {rule} <= high")
