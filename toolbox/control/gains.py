"""Named gains: what each law declares about its gains, and the one conversion
between named gains (a mapping) and gain arrays (columns in the law's order).

Every law carries ``gain_specs``, a tuple of :class:`GainSpec` in the order of
its gain columns; ``gain_names`` is derived from it. Search spaces, logs, JSON
output, reports and the campaign go through :func:`gains_to_array` and
:func:`gains_to_dict`, never through a positional tuple or a dict's key order.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.errors import ConfigError

Array = NDArray[np.float64]

#: Range of a non-zero gain (1/s, rad/s ... whatever the gain's unit): the
#: simulators and the eq. 15 check stay inside the float range there.
GAIN_MIN, GAIN_MAX = 1e-6, 1e6


@dataclass(frozen=True)
class GainSpec:
    """One gain of a law.

    Attributes
    ----------
    name : str
        Name used everywhere (config keys, logs, JSON), e.g. ``lam``.
    unit : str
        Physical unit, e.g. ``1/s``.
    default : float
        Default value (the ``[controller.<law>]`` default).
    bounds : tuple of float
        Default ``(low, high)`` search bounds of tuning (``[tuning]`` may override).
    strictly_positive : bool
        True: the gain must be > 0; False: >= 0.
    description : str
        One line for log schemas and docs.
    """

    name: str
    unit: str
    default: float
    bounds: tuple[float, float]
    strictly_positive: bool
    description: str


class HasGains(Protocol):
    """Anything (law class or instance) that declares ``name`` and ``gain_specs``."""

    name: str
    gain_specs: tuple[GainSpec, ...]


def names_of(specs: tuple[GainSpec, ...]) -> tuple[str, ...]:
    """The gain names of ``specs``, in column order."""
    return tuple(s.name for s in specs)


def gain_names(law: HasGains) -> tuple[str, ...]:
    """The gain names of ``law``, in column order."""
    return names_of(law.gain_specs)


def default_values(law: HasGains) -> dict[str, float]:
    """The declared default of every gain of ``law``, by name."""
    return {s.name: s.default for s in law.gain_specs}


def default_bounds(law: HasGains) -> dict[str, tuple[float, float]]:
    """The declared default search bounds of every gain of ``law``, by name."""
    return {s.name: s.bounds for s in law.gain_specs}


def gains_to_array(law: HasGains, gains: Mapping[str, Any]) -> Array:
    """Named gains -> vector (G,) in ``law``'s column order.

    Raises
    ------
    ConfigError
        A name the law does not have, or a gain of the law missing.
    """
    names = gain_names(law)
    unknown = sorted(set(gains) - set(names))
    if unknown:
        raise ConfigError(f"{law.name} has no gain '{unknown[0]}' (allowed: {', '.join(names)})")
    missing = [n for n in names if n not in gains]
    if missing:
        raise ConfigError(f"{law.name} gain '{missing[0]}' is missing (needs: {', '.join(names)})")
    return np.array([float(gains[n]) for n in names])


def gains_to_dict(law: HasGains, row: ArrayLike) -> dict[str, float]:
    """Vector (G,) in ``law``'s column order -> named gains (plain floats)."""
    values = np.asarray(row, dtype=float).reshape(-1)
    names = gain_names(law)
    if values.size != len(names):
        raise ConfigError(
            f"{law.name} takes {len(names)} gains ({', '.join(names)}), got {values.size}"
        )
    return dict(zip(names, values.tolist(), strict=True))


def gain_columns(law: HasGains, rows: ArrayLike) -> dict[str, Array]:
    """Gain rows (B, G) -> one (B,) column per gain name (for logging a batch)."""
    g = np.atleast_2d(np.asarray(rows, dtype=float))
    return {name: g[:, j] for j, name in enumerate(gain_names(law))}


def check_gain_range(law: HasGains, row: ArrayLike, where: str) -> None:
    """Each non-zero gain of one row within ``[GAIN_MIN, GAIN_MAX]`` (a one-line
    :class:`ConfigError` prefixed with ``where`` otherwise)."""
    values = np.asarray(row, dtype=float).reshape(-1)
    for name, v in zip(gain_names(law), values, strict=True):
        if v != 0.0 and not GAIN_MIN <= v <= GAIN_MAX:
            raise ConfigError(
                f"{where}: {law.name} gain {name} = {float(v)!r} is out of range "
                f"(allowed: 0 where the law allows it, or [{GAIN_MIN:g}, {GAIN_MAX:g}])"
            )
