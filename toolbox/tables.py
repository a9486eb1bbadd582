"""Tables of numbers as text: one cell rule for the terminal and the markdown reports.

Every table the toolbox prints (``sosmc tune``, ``campaign``, ``certify``,
``compare-laws``, ``bench``) or writes (the campaign report, the law comparison)
formats its cells with :func:`cell`: ``None`` and NaN (no value, does not apply)
as ``-``, bools as ``yes``/``no``, infinities as ``inf``/``-inf``, floats
(numpy's included) with a number of significant digits, anything else as its text.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np


def cell(v: Any, digits: int = 4) -> str:
    """One table cell: floats with ``digits`` significant digits, None/NaN as ``-``,
    bools as ``yes``/``no``, infinities as ``inf``/``-inf``."""
    if v is None:
        return "-"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, numbers.Real) and not isinstance(v, numbers.Integral):
        v = float(v)
        if math.isnan(v):
            return "-"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return f"{v:.{digits}g}"
    return str(v)


def text_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain table for the terminal, columns right-aligned under a dashed rule."""
    text = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in text)) for i, h in enumerate(headers)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(headers, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)) for r in text]
    return "\n".join(lines)


def md_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)
