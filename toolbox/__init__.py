"""AUV heading-control design toolbox.

REMUS 100 sway-yaw model, linearised Nomoto model, super-twisting (second-order
sliding-mode) heading controller and baselines, batch closed-loop simulation,
metaheuristic tuning and run recording to MCAP and Rerun.

The front door for scripts and notebooks (each name is imported on first use,
so ``import toolbox`` is cheap)::

    import toolbox

    cfg = toolbox.Config()                          # or toolbox.load_config("my.toml")
    cfg = toolbox.load_profile("engineering")       # a shipped profile (a file laid over)
    lin = toolbox.linearise(cfg)                    # Nomoto K, T1, T2, T3, poles
    sim = toolbox.simulate(cfg, scenarios="all")    # step responses; .to_frame()
    res = toolbox.tune(cfg, optimizer="sar", budget=400)   # .best, .to_frame()
    cert = toolbox.certify(cfg, res.best)           # fresh plants: .deployable, .to_frame()
    rep = toolbox.check_conditions(cfg, res.best_gains)    # eq. 15, with margins
    ctrl = toolbox.HeadingController(...)           # one vehicle, in your own loop
    ref = toolbox.ReferenceModel(dt=0.01)           # smooth psi_d for it (docs/step_api.md)
    val = toolbox.validate(my_plant, res)           # the design on your simulator
    rep = toolbox.trace_metrics(frame)              # metrics of any recorded trace
    frame = toolbox.load_topic("logs", "/controller/state")

``docs/architecture.md`` maps the packages behind these names.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"
APP_ID = "auv-sosmc-toolbox"

#: Public name -> module that defines it.
_EXPORTS: dict[str, str] = {
    "Config": "toolbox.config",
    "load_config": "toolbox.config",
    "load_profile": "toolbox.profiles",
    "SwayYawModel": "toolbox.plant.model",
    "linearise": "toolbox.sim.setup",
    "build_closed_loop": "toolbox.sim.setup",
    "simulate": "toolbox.sim.run",
    "SimulationResult": "toolbox.sim.run",
    "tune": "toolbox.tuning.run",
    "TuningResult": "toolbox.tuning.run",
    "certify": "toolbox.certificate.run",
    "CertificateResult": "toolbox.certificate.run",
    "check_conditions": "toolbox.symbolic.report",
    "ConditionsReport": "toolbox.symbolic.report",
    "HeadingController": "toolbox.sim.controller",
    "ControllerState": "toolbox.sim.controller",
    "Actuator": "toolbox.plant.actuator",
    "ReferenceModel": "toolbox.sim.reference_model",
    "make_optimizer": "toolbox.optim.registry",
    "load_topic": "toolbox.recording.query",
    "load_run": "toolbox.recording.query",
    "runs_table": "toolbox.recording.query",
    "validate": "toolbox.validation.run",
    "ValidationResult": "toolbox.validation.result",
    "HeadingPlant": "toolbox.validation.protocol",
    "PlantStart": "toolbox.validation.protocol",
    "PlantOutput": "toolbox.validation.protocol",
    "ToolboxPlant": "toolbox.validation.toolbox_plant",
    "trace_metrics": "toolbox.validation.trace_metrics",
    "Trace": "toolbox.sim.trace",
}

__all__ = ["APP_ID", "__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    """Import the module behind a public name on first use."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'toolbox' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
