"""``[certificate]``: how many fresh plants certify a design, and at what confidence."""

from __future__ import annotations

from dataclasses import dataclass

from toolbox.certificate.stats import minimum_plants
from toolbox.config_io import SEED_MAX, require, require_fields

#: Most plants one certificate may draw (a certificate of epsilon = 1e-4 at 99.9 % needs 69 075).
PLANTS_MAX = 100_000


@dataclass(frozen=True)
class CertificateSettings:
    """``[certificate]``: a probabilistic certificate on plants drawn fresh from ``[uncertainty]``.

    A design is certified when the exact (Clopper-Pearson) upper bound, at
    ``confidence``, on the probability that a random plant of the box breaks a
    requirement is at most ``epsilon`` (:mod:`toolbox.certificate.stats`).

    Attributes
    ----------
    epsilon : float
        Largest acceptable violation probability, in (0, 1) (default 0.05).
    confidence : float
        Confidence ``1 - beta`` of the bound, in (0, 1) (default 0.99).
    plants : int
        Plants drawn, N; 0 (default) is the smallest N that certifies with no
        violation, ``ceil(ln(1 - confidence) / ln(1 - epsilon))`` (90 at the
        defaults). A given N must lie between that minimum and :data:`PLANTS_MAX`.
    seed : int
        Seed of the certificate's own stream of plants and noise (default 0,
        reserved for the certificate: no tuning or validation draw uses it).
    after_tune : bool
        Certify every tuned design at the end of ``tune`` (default true).
    """

    epsilon: float = 0.05
    confidence: float = 0.99
    plants: int = 0
    seed: int = 0
    after_tune: bool = True

    def __post_init__(self) -> None:
        require_fields(self, "certificate.")
        require(0.0 < self.epsilon < 1.0, "certificate.epsilon", self.epsilon, "0 < epsilon < 1")
        require(
            0.0 < self.confidence < 1.0,
            "certificate.confidence",
            self.confidence,
            "0 < confidence < 1",
        )
        need = self.minimum
        require(
            need <= PLANTS_MAX,
            "certificate.epsilon",
            self.epsilon,
            f"a bound that at most {PLANTS_MAX} plants can reach at confidence "
            f"{self.confidence:g}; this one needs {need}",
        )
        require(
            self.plants == 0 or need <= self.plants <= PLANTS_MAX,
            "certificate.plants",
            self.plants,
            f"0 = the minimum, or {need} <= plants <= {PLANTS_MAX}: fewer than {need} "
            f"plants cannot reach epsilon = {self.epsilon:g} at confidence {self.confidence:g}",
        )
        require(0 <= self.seed <= SEED_MAX, "certificate.seed", self.seed, "0 <= seed <= 2**63 - 1")

    @property
    def minimum(self) -> int:
        """Smallest N certifying with no violation (:func:`.stats.minimum_plants`)."""
        return minimum_plants(self.epsilon, self.confidence)

    @property
    def size(self) -> int:
        """Plants the certificate draws: ``plants``, or the minimum when 0."""
        return self.plants or self.minimum
