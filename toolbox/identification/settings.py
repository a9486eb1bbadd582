"""Settings of ``sosmc identify`` (a TOML file, strict; every key optional).

::

    structures = ["prestero", "full"]   # candidates (default: every structure)
    folds = 3                  # cross-validation folds over the trials
    signals = ["v", "r", "delta"]   # signals in the cost (psi may be added)
    rate_max_deg_s = inf       # the servo rate limit to use when the data do not show one

    [noise]                    # 0 = estimated from the data
    psi_deg = 0.0

    [mass]                     # given: the data determine accelerations only
    m = 30.48
    Izz = 3.45
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from toolbox.config_io import from_dict, read_toml, require, require_fields
from toolbox.identification.family import STRUCTURES, MassProperties

#: How the intervals are computed (:mod:`~toolbox.identification.profile`, :mod:`.stats`).
INTERVALS = ("profile", "wald")
#: Signals a fit may use, with their state index.
SIGNAL_INDEX = {"v": 0, "r": 1, "psi": 2, "delta": 3}


@dataclass(frozen=True)
class NoiseSettings:
    """Measurement noise (standard deviation) of each signal; 0 = estimate from the data.

    ``floor``: an estimate at most this fraction of the signal's largest magnitude
    is the rounding of a noise-free log, not a sensor's noise, and is refused like
    an estimate of 0 (a 32-bit float log rounds at 6e-8 of full scale, a decimal
    log of doubles at about 1e-16).
    """

    v_m_s: float = 0.0
    r_deg_s: float = 0.0
    psi_deg: float = 0.0
    delta_deg: float = 0.0
    floor: float = 1e-9

    def __post_init__(self) -> None:
        for key in ("v_m_s", "r_deg_s", "psi_deg", "delta_deg"):
            value = getattr(self, key)
            require(math.isfinite(value) and value >= 0, f"noise.{key}", value, ">= 0")
        require(0.0 <= self.floor <= 1e-3, "noise.floor", self.floor, "0 to 1e-3")

    def given(self) -> tuple[float, float, float, float]:
        """``(v, r, psi, delta)`` in SI units (0 = estimate)."""
        return (
            self.v_m_s,
            math.radians(self.r_deg_s),
            math.radians(self.psi_deg),
            math.radians(self.delta_deg),
        )


@dataclass(frozen=True)
class ProfileSettings:
    """``[profile]``: the search of the profile-likelihood intervals
    (:mod:`~toolbox.identification.profile`).

    ``tolerance``: an end is found when the signed root of the cost's rise is
    within this share of ``z`` (0.01: 1 % of the half-width), in (0, 0.5];
    ``max_refits``: most refits per end, 1 to 50; ``restart_drop``: a refit this
    many residual variances below the optimum's cost is a lower minimum the fit
    restarts from, > 0; ``restarts``: most such restarts (then the intervals are
    taken as they come), 0 to 20.
    """

    tolerance: float = 0.01
    max_refits: int = 6
    restart_drop: float = 1.0
    restarts: int = 3

    def __post_init__(self) -> None:
        require_fields(self, "profile.")
        require(0.0 < self.tolerance <= 0.5, "profile.tolerance", self.tolerance, "0 < x <= 0.5")
        require(1 <= self.max_refits <= 50, "profile.max_refits", self.max_refits, "1 to 50")
        require(
            math.isfinite(self.restart_drop) and self.restart_drop > 0.0,
            "profile.restart_drop", self.restart_drop, "> 0 residual variances",
        )  # fmt: skip
        require(0 <= self.restarts <= 20, "profile.restarts", self.restarts, "0 to 20")


@dataclass(frozen=True)
class IdentificationSettings:
    """How ``identify`` fits, compares and reports.

    Attributes
    ----------
    structures : tuple of str
        Candidate structures (:data:`~toolbox.identification.family.STRUCTURES`).
    folds : int
        Cross-validation folds: trials sorted by mean speed, then name, dealt
        round-robin; each candidate is fitted on all folds but one and scored
        on the one left out. 1 = no selection (the first structure is used).
    parsimony : float
        Candidates whose held-out cost is within this fraction of the best
        count as tied; the one with fewest parameters wins.
    signals : tuple of str
        Signals in the cost: ``v``, ``r``, ``delta``, ``psi``.
    hold : str
        Inputs over a step: ``mid`` (mean of the two samples) or ``start``.
    speed_window : float
        Smoothing window of the measured surge speed, s (0 = as measured, ``inf``
        = each trial's mean; :func:`~toolbox.identification.data.smooth_speed`).
    horizons : tuple of float
        Window lengths (s) of the staged fit before the whole trials
        (:func:`~toolbox.identification.fit.staged_fit`); empty = none.
    stride : int
        Residuals at every ``stride``-th sample in the cross-validation fits.
    final_stride : int
        The same for the final fit (1 = every sample).
    max_nfev : int
        Most replays per fit.
    fit_initial_state : bool
        In the final fit, fit each trial's initial state (nuisance parameters;
        else it is the trial's first sample, whose noise then biases the fit a
        little).
    speed_offset : bool
        In the final fit, with ``speed_window = inf`` (each trial's speed its
        measured mean), fit each trial's speed offset as a nuisance parameter
        with the prior sd ``sigma_u / sqrt(N)`` (errors in variables: the mean's
        own error then widens the intervals instead of biasing the estimates).
        Ignored for other windows.
    level : float
        Coverage of the reported intervals (and of the ``[uncertainty]`` box).
    intervals : str
        ``profile``: profile-likelihood intervals (the cost re-minimised over the
        other parameters along each one, :mod:`~toolbox.identification.profile`;
        about 12 refits per parameter); ``wald``: ``theta +- z sd`` from the
        covariance alone (linearised; too narrow where the model is far from
        linear in a weakly determined group of parameters).
    lags : int
        Lags of the residual autocorrelation check.
    delta_max_deg : float
        Servo position limit, deg (given); 0 = the larger of 15 deg and the
        largest command in the trials.
    rate_limit : str
        ``test``: fit a servo rate limit and keep it when the data show one;
        ``off``: never.
    rate_max_deg_s : float
        The rate limit used when the data do not determine one (``inf`` = none).
    profile : ProfileSettings
        The profile-likelihood search (``intervals = "profile"``).
    noise : NoiseSettings
    mass : MassProperties
    """

    structures: tuple[str, ...] = tuple(STRUCTURES)
    folds: int = 3
    parsimony: float = 0.02
    signals: tuple[str, ...] = ("v", "r", "delta")
    hold: str = "mid"
    speed_window: float = 2.0
    horizons: tuple[float, ...] = (2.0, 8.0, 32.0)
    stride: int = 5
    final_stride: int = 1
    max_nfev: int = 60
    fit_initial_state: bool = True
    speed_offset: bool = True
    level: float = 0.95
    intervals: str = "profile"
    lags: int = 20
    delta_max_deg: float = 0.0
    rate_limit: str = "test"
    rate_max_deg_s: float = math.inf
    profile: ProfileSettings = field(default_factory=ProfileSettings)
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    mass: MassProperties = field(default_factory=MassProperties)

    def __post_init__(self) -> None:
        require_fields(self)
        bad = [s for s in self.structures if s not in STRUCTURES]
        require(
            bool(self.structures) and not bad,
            "structures",
            list(self.structures),
            ", ".join(STRUCTURES),
        )
        require(1 <= self.folds <= 50, "folds", self.folds, "1 to 50")
        require(0.0 <= self.parsimony < 1.0, "parsimony", self.parsimony, "0 <= p < 1")
        bad_sig = [s for s in self.signals if s not in SIGNAL_INDEX]
        require(
            "r" in self.signals and not bad_sig,
            "signals",
            list(self.signals),
            "v, r, psi, delta (r included)",
        )
        require(self.hold in ("mid", "start"), "hold", self.hold, "mid, start")
        require(
            0.0 <= self.speed_window <= 60.0 or self.speed_window == math.inf,
            "speed_window",
            self.speed_window,
            "0 to 60 s, or inf (the trial's mean)",
        )
        for key in ("stride", "final_stride"):
            require(1 <= getattr(self, key) <= 100, key, getattr(self, key), "1 to 100")
        require(5 <= self.max_nfev <= 10_000, "max_nfev", self.max_nfev, "5 to 10000")
        require(
            all(math.isfinite(h) and h > 0 for h in self.horizons),
            "horizons",
            list(self.horizons),
            "positive window lengths, s",
        )
        require(0.5 <= self.level < 1.0, "level", self.level, "0.5 <= level < 1")
        require(self.intervals in INTERVALS, "intervals", self.intervals, ", ".join(INTERVALS))
        require(1 <= self.lags <= 1000, "lags", self.lags, "1 to 1000")
        require(0.0 <= self.delta_max_deg <= 45.0, "delta_max_deg", self.delta_max_deg, "0 to 45")
        require(self.rate_limit in ("test", "off"), "rate_limit", self.rate_limit, "test, off")
        require(self.rate_max_deg_s > 0, "rate_max_deg_s", self.rate_max_deg_s, "> 0 or inf")

    @property
    def fitted(self) -> tuple[bool, bool, bool, bool]:
        """Per state ``(v, r, psi, delta)``: in the cost."""
        f = [False] * 4
        for s in self.signals:
            f[SIGNAL_INDEX[s]] = True
        return f[0], f[1], f[2], f[3]


def load_identification_settings(path: str | None) -> IdentificationSettings:
    """The defaults, or a TOML file's settings (unknown keys are errors)."""
    if path is None:
        return IdentificationSettings()
    return from_dict(IdentificationSettings, read_toml(path, "identification settings"), path)
