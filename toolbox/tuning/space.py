"""Search spaces: which gains of a law an optimizer moves, within which bounds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toolbox.control.gains import HasGains, check_search_bounds, gain_names
from toolbox.errors import ConfigError
from toolbox.tuning.settings import SPACES, TuningSettings

Array = NDArray[np.float64]

#: Gains the ``paper`` space tunes, per law (the paper tunes the super-twisting ``wt`` alone).
PAPER_GAINS: dict[str, tuple[str, ...]] = {"sosmc": ("wt",)}

#: The ``reduced`` space per law: (tuned gains, the factor fixed at 1, the tuned gains that
#: stand for their product with it). The super-twisting law only uses ``wt mu1`` and
#: ``wt mu2`` (``wt U_st`` with ``U_st`` linear in ``mu1``, ``mu2``, eq. 14).
REDUCED_GAINS: dict[str, tuple[tuple[str, ...], str, tuple[str, ...]]] = {
    "sosmc": (("lam", "mu1", "mu2"), "wt", ("mu1", "mu2"))
}


@dataclass(frozen=True)
class SearchSpace:
    """A box over some gains of a law; the others stay fixed.

    Attributes
    ----------
    name : str
        ``paper`` (sosmc: wt alone, D = 1), ``full`` (every gain of the law) or
        ``reduced`` (sosmc: lam, wt mu1, wt mu2 with wt = 1, D = 3).
    law_gains : tuple of str
        Every gain of the law, in its column order (``law.gain_names``).
    names : tuple of str
        The tuned gains, in the order of a candidate's coordinates.
    bounds : ndarray, shape (D, 2)
        ``(low, high)`` per tuned gain.
    fixed : ndarray, shape (G,)
        Values of every gain; the tuned ones are overwritten by the candidate.
    """

    name: str
    law_gains: tuple[str, ...]
    names: tuple[str, ...]
    bounds: Array
    fixed: Array

    @property
    def dim(self) -> int:
        """Number of tuned gains D."""
        return len(self.names)

    def to_gains(self, X: Array) -> Array:
        """Candidates (B, D) -> full gain rows (B, G) in the law's column order."""
        X = np.atleast_2d(X)
        gains = np.tile(self.fixed, (X.shape[0], 1))
        for j, name in enumerate(self.names):
            gains[:, self.law_gains.index(name)] = X[:, j]
        return gains


def tuned_gains(law: HasGains, space: str) -> tuple[str, ...]:
    """The gains ``space`` tunes for ``law`` (a one-line error where it does not apply)."""
    if space not in SPACES:
        raise ConfigError(f"space '{space}' is unknown (allowed: {', '.join(SPACES)})")
    if space == "full":
        return gain_names(law)
    if space == "reduced":
        if law.name not in REDUCED_GAINS:
            raise ConfigError(
                f"the reduced space applies to {', '.join(REDUCED_GAINS)} only, not {law.name} "
                "(allowed: --space full)"
            )
        return REDUCED_GAINS[law.name][0]
    if law.name not in PAPER_GAINS:
        raise ConfigError(
            f"the paper space applies to {', '.join(PAPER_GAINS)} only, not {law.name} "
            "(allowed: --space full)"
        )
    return PAPER_GAINS[law.name]


def make_space(
    law: HasGains, tuning: TuningSettings, fixed: Array, name: str | None = None
) -> SearchSpace:
    """The ``paper``, ``full`` or ``reduced`` space of ``law`` with the ``[tuning]`` bounds.

    ``fixed`` holds the values (G,) of the gains the space does not tune. The
    ``reduced`` space of the super-twisting law tunes ``(lam, wt mu1, wt mu2)``:
    ``wt`` is fixed at 1 and ``mu1``, ``mu2`` range over the products of their
    bounds with those of ``wt``.
    """
    name = name or tuning.space
    names = tuned_gains(law, name)
    box = dict(tuning.bounds(law.name))
    values = np.array(fixed, dtype=float)
    if name == "reduced":
        _, factor, scaled = REDUCED_GAINS[law.name]
        lo, hi = box[factor]
        box.update({n: (box[n][0] * lo, box[n][1] * hi) for n in scaled})
        specs = {spec.name: spec for spec in law.gain_specs}
        for n in scaled:  # products of two boxes in range may leave it
            where = f"tuning: the reduced space's {factor} {n} ({n}_bounds x {factor}_bounds)"
            check_search_bounds(specs[n], box[n], where)
        values[gain_names(law).index(factor)] = 1.0
    bounds = np.array([box[n] for n in names], dtype=float)
    return SearchSpace(name, gain_names(law), names, bounds, values)
