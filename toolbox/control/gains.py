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
from numbers import Real
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.errors import ConfigError

Array = NDArray[np.float64]

#: Range of a gain that must be positive (1/s, rad/s ... whatever the gain's unit):
#: the simulators and the eq. 15 check stay inside the float range there. A gain that
#: may be 0 (PID's ``ki``, ``kd``) is in ``[0, GAIN_MAX]`` (:func:`gain_range`).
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

    @property
    def name(self) -> str: ...

    @property
    def gain_specs(self) -> tuple[GainSpec, ...]: ...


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
    bad = [n for n in names if isinstance(gains[n], bool) or not isinstance(gains[n], Real)]
    if bad:
        raise ConfigError(f"{law.name} gains: {bad[0]} = {gains[bad[0]]!r} must be a real number")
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


def gain_range(spec: GainSpec) -> tuple[float, float]:
    """The values gain ``spec`` may take: ``[GAIN_MIN, GAIN_MAX]`` for a gain that must be
    > 0, ``[0, GAIN_MAX]`` for one that may be 0 (a tiny ``ki`` or ``kd`` is harmless,
    a tiny divisor such as ``phi`` or ``lam`` is not). Search bounds lie in it too."""
    return (GAIN_MIN if spec.strictly_positive else 0.0), GAIN_MAX


def range_text(spec: GainSpec) -> str:
    """``[1e-06, 1e+06]`` or ``[0, 1e+06]``: :func:`gain_range` as text."""
    low, high = gain_range(spec)
    return f"[{low:g}, {high:g}]"


def check_gain_range(law: HasGains, row: ArrayLike, where: str) -> None:
    """Each gain of one row within :func:`gain_range` (a one-line :class:`ConfigError`
    prefixed with ``where`` otherwise)."""
    values = np.asarray(row, dtype=float).reshape(-1)
    for spec, v in zip(law.gain_specs, values, strict=True):
        low, high = gain_range(spec)
        if not low <= v <= high:
            raise ConfigError(
                f"{where}: {law.name} gain {spec.name} = {float(v)!r} is out of range "
                f"(allowed: {range_text(spec)})"
            )


def check_search_bounds(spec: GainSpec, bounds: Any, where: str) -> None:
    """Search bounds ``[low, high]`` of gain ``spec``: two numbers, ``low < high``, both
    within :func:`gain_range` (so every point of the box is a gain the toolbox accepts)."""
    ok = isinstance(bounds, (tuple, list)) and len(bounds) == 2
    ok = ok and all(isinstance(b, Real) and not isinstance(b, bool) for b in bounds)
    low, high = gain_range(spec)
    if not (ok and low <= bounds[0] < bounds[1] <= high):
        shown = list(bounds) if isinstance(bounds, (tuple, list)) else bounds
        raise ConfigError(
            f"{where} = {shown!r} is out of range (allowed: [low, high] with "
            f"{low:g} <= low < high <= {high:g})"
        )
