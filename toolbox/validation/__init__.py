"""Validation on someone else's simulator, and metrics on any recorded trace.

- :func:`validate` (``toolbox.validate``): a design's scenarios through any plant
  that follows :class:`HeadingPlant` (reset, advance, output), through the step
  API, with the simulator's disturbance and noise conventions, measured and
  judged exactly as ``toolbox.simulate`` measures and judges;
- :class:`ToolboxPlant`: the toolbox's own plant behind that protocol;
- :class:`NlsysPlant`: a python-control ``NonlinearIOSystem`` behind it;
- :func:`load_plant`: a plant from ``module:factory`` (``sosmc validate --plant``);
- :class:`HeldSamples`: per scenario, the samples on which the controller held its
  command (``ValidationResult.faults``).

``docs/validation.md`` states the protocol and the conventions.
"""

from toolbox.validation.faults import HeldSamples
from toolbox.validation.nlsys_plant import NlsysPlant
from toolbox.validation.protocol import HeadingPlant, PlantOutput, PlantStart, check_plant
from toolbox.validation.result import ValidationResult
from toolbox.validation.run import validate
from toolbox.validation.toolbox_plant import ToolboxPlant

__all__ = [
    "HeadingPlant",
    "HeldSamples",
    "NlsysPlant",
    "PlantOutput",
    "PlantStart",
    "ToolboxPlant",
    "ValidationResult",
    "check_plant",
    "validate",
]
