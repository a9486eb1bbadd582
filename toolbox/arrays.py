"""Arrays handed in by a user: real numbers of the expected shape, or a one-line error.

numpy turns almost anything into a float array (``"1.5"`` into 1.5, ``True`` into
1.0, a complex number with a warning) or fails with its own message; the front
doors of the toolbox use :func:`real_array` instead, so a string, bool or complex
value is a :class:`~toolbox.errors.ConfigError` naming the argument.
"""

from __future__ import annotations

import numbers
from numbers import Real
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError


def describe(value: Any) -> str:
    """A short, one-line description of ``value`` for an error message."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    text = repr(value)
    return text if len(text) <= 40 and "\n" not in text else f"a {type(value).__name__}"


def real_number(owner: str, key: str, value: Any, unit: str) -> float:
    """``value`` as a float if it is one real number (a Python or numpy scalar, or a
    0-d array); a one-line :class:`ConfigError` naming ``owner: key`` otherwise.

    Non-finite numbers pass: they are values, not types.
    """
    if type(value) is float:  # the common case, fast
        return value
    scalar = value
    if isinstance(value, np.ndarray) and value.ndim == 0:
        scalar = value[()]
    is_bool = isinstance(scalar, (bool, np.bool_))
    if is_bool or not isinstance(scalar, numbers.Real):
        raise ConfigError(f"{owner}: {key} = {describe(value)} must be one real number ({unit})")
    return float(scalar)


def real_array(values: Any, what: str) -> NDArray[np.float64]:
    """``values`` as a float array if every entry is a real number (not a string, bool
    or complex); a one-line :class:`ConfigError` naming ``what`` otherwise."""
    try:
        raw = np.asarray(values)
        ok = raw.dtype.kind in "iuf" or (raw.dtype.kind == "O" and all(_real(v) for v in raw.flat))
        if ok and raw.dtype.kind != "O" and not isinstance(values, np.ndarray):
            # numpy makes [True, 0.5] a float array: look at what was handed in
            ok = all(_real(v) for v in np.asarray(values, dtype=object).flat)
        if ok:
            return np.asarray(raw, dtype=float)
    except (TypeError, ValueError):  # ragged nesting
        pass
    text = repr(values) if len(repr(values)) <= 40 else f"a {type(values).__name__}"
    raise ConfigError(f"{what} = {text} must be real numbers")


def _real(value: Any) -> bool:
    """One real number that is not a bool (Python or numpy)."""
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_))
