"""Search spaces: which super-twisting gains an optimizer moves, within which bounds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolbox.control.settings import SoSMCGains
from toolbox.tuning.settings import TuningSettings

Array = NDArray[np.float64]
GAIN_NAMES = ("lam", "mu1", "mu2", "wt")


@dataclass(frozen=True)
class SearchSpace:
    """A box over some of the gains ``(lam, mu1, mu2, wt)``; the others stay fixed.

    Attributes
    ----------
    name : str
        ``paper`` (wt alone, D = 1) or ``full`` (all four, D = 4).
    names : tuple of str
        The tuned gains, in the order of a candidate's coordinates.
    bounds : ndarray, shape (D, 2)
        ``(low, high)`` per tuned gain.
    fixed : ndarray, shape (4,)
        Values of every gain; the tuned ones are overwritten by the candidate.
    """

    name: str
    names: tuple[str, ...]
    bounds: Array
    fixed: Array

    @property
    def dim(self) -> int:
        """Number of tuned gains D."""
        return len(self.names)

    def to_gains(self, X: Array) -> Array:
        """Candidates (B, D) -> full gain rows (B, 4) in ``GAIN_NAMES`` order."""
        X = np.atleast_2d(X)
        gains = np.tile(self.fixed, (X.shape[0], 1))
        for j, name in enumerate(self.names):
            gains[:, GAIN_NAMES.index(name)] = X[:, j]
        return gains


def make_space(tuning: TuningSettings, base: SoSMCGains, name: str | None = None) -> SearchSpace:
    """The ``paper`` or ``full`` space of the ``[tuning]`` settings."""
    name = name or tuning.space
    names = ("wt",) if name == "paper" else GAIN_NAMES
    bounds = np.array([getattr(tuning, f"{n}_bounds") for n in names], dtype=float)
    fixed = np.array([base.lam, base.mu1, base.mu2, base.wt])
    return SearchSpace(name, names, bounds, fixed)
