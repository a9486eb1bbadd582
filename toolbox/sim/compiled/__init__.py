"""Compiled batch closed-loop simulator (CasADi SX -> C -> shared library).

The closed-loop step (plant RK4, discrete controller with zero-order hold,
divergence flagging, metric accumulators) is built from the same plant functions
as the numpy reference path, folded over the horizon, generated as C, compiled
once and cached on disk. :func:`evaluate` is the entry point. The plant's numbers
are run-time inputs (:class:`PlantCase`, one per candidate if wanted): one kernel
per law and structure serves any plant.
"""

from toolbox.sim.compiled.backend import (
    CompiledSimulator,
    ScenarioResult,
    compiled_available,
    evaluate,
    numpy_results,
)
from toolbox.sim.compiled.build import (
    CompilerNotFoundError,
    Kernel,
    build_kernel,
    cache_directory,
    find_compiler,
)
from toolbox.sim.compiled.plants import PlantCase, PlantStructure

__all__ = [
    "CompiledSimulator",
    "CompilerNotFoundError",
    "Kernel",
    "PlantCase",
    "PlantStructure",
    "ScenarioResult",
    "build_kernel",
    "cache_directory",
    "compiled_available",
    "evaluate",
    "find_compiler",
    "numpy_results",
]
