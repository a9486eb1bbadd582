"""The certificate's own plants and noise: a stream no tuning or validation draw uses.

Plant ``i`` of certificate seed ``S`` is drawn from ``default_rng([S, 103, i])``
(:data:`CERTIFICATE_STREAM`; the tuning members use stream 101 and the
validation members stream 102 of ``[robust] seed``, so no triple is ever
shared), and runs on its own sensor-noise realisation, that of the noise seed
``simulation.seed + 3000000 + S * 100000 + i`` (:func:`noise_seeds`). The
tuning's seeds are ``simulation.seed`` and ``simulation.seed + 2000000 + k``,
the validation's ``simulation.seed + 1000000 + k`` (k < 1000 each), so neither
reaches the certificate's range, and two certificate seeds never share a noise
seed (a certificate draws at most :data:`~toolbox.certificate.settings.PLANTS_MAX`
plants).
"""

from __future__ import annotations

from dataclasses import replace

from toolbox.certificate.settings import PLANTS_MAX
from toolbox.config import Config
from toolbox.sim.compiled import PlantCase
from toolbox.tuning.ensemble import draw_members

#: Stream of the certificate's plants in ``default_rng([seed, stream, i])``.
CERTIFICATE_STREAM = 103
#: Offset of the certificate's noise seeds from ``[simulation] seed``.
CERTIFICATE_SEED_OFFSET = 3_000_000


def draw_plants(cfg: Config, controller: str, count: int, seed: int) -> tuple[PlantCase, ...]:
    """Plants ``0 .. count - 1`` of the certificate stream of ``seed`` (the draw of
    :func:`~toolbox.tuning.ensemble.draw_members`, each with law ``controller`` on
    its nominal model at the drawn speed)."""
    return draw_members(
        replace(cfg, robust=replace(cfg.robust, seed=seed)), controller, count, CERTIFICATE_STREAM
    )


def noise_seeds(cfg: Config, count: int, seed: int) -> list[int]:
    """The noise seed of each of ``count`` certificate plants of ``seed``."""
    base = cfg.simulation.seed + CERTIFICATE_SEED_OFFSET + seed * PLANTS_MAX
    return [base + i for i in range(count)]
