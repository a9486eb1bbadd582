"""Requirements on a design, as in a response-optimisation tool.

:class:`RequirementSettings` (the ``[requirements]`` section) holds one upper limit
per requirement and whether the requirements are only reported or enforced;
:func:`evaluate` checks metric dicts (one per scenario x plant) against them and
returns a :class:`RequirementReport`.
"""

from toolbox.requirements.evaluate import (
    RequirementReport,
    evaluate,
    evaluate_on_plant,
    reasons,
    rows_violation,
    summary,
)
from toolbox.requirements.need import holding_p2p, p2p_need, reported_need
from toolbox.requirements.settings import MODES, P2P_BASES, REQUIREMENTS, RequirementSettings

__all__ = [
    "MODES",
    "P2P_BASES",
    "REQUIREMENTS",
    "RequirementReport",
    "RequirementSettings",
    "evaluate",
    "evaluate_on_plant",
    "holding_p2p",
    "p2p_need",
    "reasons",
    "reported_need",
    "rows_violation",
    "summary",
]
