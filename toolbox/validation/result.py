"""A design's step responses on a foreign plant, as a result object (``sosmc validate``).

The same style as :class:`toolbox.sim.run.SimulationResult`: ``rows`` (one per
scenario: every metric, the holding need and the excess peak-to-peak),
``requirements`` (the verdicts, worst over the scenarios), ``to_dict()`` (what
``sosmc validate --json`` prints without the run paths), ``to_frame()`` and
``record(logs)`` (a run folder of kind ``validation``). ``faults`` counts, per
scenario, the samples on which the controller held its command (a measurement out
of the step API's ranges); a scenario with one fails its verdict.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from toolbox.config import Config
from toolbox.requirements import RequirementReport
from toolbox.sim.closed_loop import Trajectories
from toolbox.validation.faults import HeldSamples
from toolbox.validation.measure import requirement_block, requirement_report, scenario_rows_met

if TYPE_CHECKING:
    import pandas as pd


@dataclass(frozen=True)
class ValidationResult:
    """One design run through a plant over the scenarios of its config.

    Attributes
    ----------
    plant : str
        The plant's label (``--plant`` spec, ``plant.name`` or its class).
    controller : str
        Law name.
    gains : dict of str to float
        The design's gains by name.
    seed : int
        Seed of the sensor noise (the simulator's streams).
    rows : tuple of dict
        Per scenario, as :attr:`toolbox.sim.run.SimulationResult.rows`.
    trajectories : list of Trajectories
        The traces, one per scenario (batch of one).
    config : Config
        The design's effective config (its gains in ``[controller.<law>]``).
    inputs : dict of str to bool
        ``disturbance`` and ``current``: which inputs the plant was given.
    rudder_signal : str
        ``fin`` (the plant's fin angle) or ``command`` (the plant reports none:
        the rudder metrics measure the command after the position limit).
    holding_need : str
        ``model`` or ``data (harmonic|lowpass)``: where the holding need comes from.
    design : str
        Where the design came from (``config``, ``gains``, ``tuning result``, ``run <id>``).
    faults : tuple of HeldSamples
        Per scenario: the controller samples and those on which the controller held
        its command, per culprit (:class:`~toolbox.validation.faults.HeldSamples`).
    """

    plant: str
    controller: str
    gains: dict[str, float]
    seed: int
    rows: tuple[dict[str, Any], ...]
    trajectories: list[Trajectories]
    config: Config
    inputs: dict[str, bool]
    rudder_signal: str
    holding_need: str
    design: str
    faults: tuple[HeldSamples, ...] = ()

    @property
    def requirements(self) -> RequirementReport:
        """The ``[requirements]`` over the scenarios (batch of one), on the metrics."""
        return requirement_report(self.config, self.rows)

    @property
    def held_samples(self) -> int:
        """Controller samples that held their command, over the scenarios."""
        return sum(f.held for f in self.faults)

    @property
    def deployable(self) -> bool:
        """Every requirement met on this plant, and no sample held (a held sample is
        one the design was not measured on)."""
        return bool(self.requirements.feasible[0]) and self.held_samples == 0

    def fault_reasons(self) -> list[str]:
        """One sentence per scenario with a held sample (``HeldSamples.reason``)."""
        return [f.reason() for f in self.faults if f.held]

    @property
    def mean_rmse_deg(self) -> float:
        """Mean over the scenarios of the heading-error RMSE, deg."""
        return float(np.mean([row["rmse_deg"] for row in self.rows]))

    def to_dict(self) -> dict[str, Any]:
        """Plain values, as ``sosmc validate --json`` prints them (without the run paths)."""
        plant = self.config.plant
        held = {f.name: f.held for f in self.faults}
        scenarios = scenario_rows_met(self.config, self.rows)
        for row in scenarios:
            row["requirements_met"] = row["requirements_met"] and not held.get(row["name"])
        block = requirement_block(self.config, self.rows)
        if self.held_samples:
            block["deployable"] = False
            block["deployable_reasons"] = [*block["deployable_reasons"], *self.fault_reasons()]
        return {
            "plant": self.plant,
            "controller": self.controller,
            "gains": dict(self.gains),
            "design": self.design,
            "design_coefficients": plant.coefficients,
            "speed": plant.speed,
            "seed": self.seed,
            "inputs": dict(self.inputs),
            "rudder_signal": self.rudder_signal,
            "holding_need": self.holding_need,
            "scenarios": scenarios,
            "mean_rmse_deg": self.mean_rmse_deg,
            "held_samples": self.held_samples,
            "faults": [f.to_dict() for f in self.faults],
            **block,
        }

    def to_frame(self) -> pd.DataFrame:
        """One row per scenario (index ``name``), the metrics as columns, and the
        controller's ``samples`` and ``held_samples``."""
        import pandas as pd

        frame = pd.DataFrame(list(self.rows)).set_index("name")
        faults = {f.name: f for f in self.faults}
        if faults:
            frame["samples"] = [faults[n].samples for n in frame.index]
            frame["held_samples"] = [faults[n].held for n in frame.index]
        return frame

    def gains_text(self) -> str:
        """``lam=0.5, mu1=0.5, ...``."""
        return ", ".join(f"{k}={v:g}" for k, v in self.gains.items())

    def record(
        self, logs: str | os.PathLike[str] = "logs", config_path: str | None = None
    ) -> dict[str, str]:
        """Write a run folder (kind ``validation``) under ``logs``: the traces on the
        simulation topics, the config (the design), the plant as a label, and the
        headline metrics; returns ``run_dir``, ``mcap`` and ``rrd``."""
        from toolbox.config_io import to_dict
        from toolbox.recording.recorder import RunRecorder
        from toolbox.sim.record import record_trajectories

        labels = {"controller": self.controller, "plant": self.plant}
        with RunRecorder.create(
            logs, "validation", to_dict(self.config), config_path=config_path,
            seed=self.seed, labels=labels,
        ) as rec:  # fmt: skip
            record_trajectories(rec, self.trajectories)
            per_scenario = {f"rmse_deg_{row['name']}": row["rmse_deg"] for row in self.rows}
            rec.set_metrics(
                {"mean_rmse_deg": self.mean_rmse_deg, "deployable": self.deployable,
                 **per_scenario, "held_samples": self.held_samples}
            )  # fmt: skip
        return {"run_dir": str(rec.run_dir), "mcap": str(rec.mcap_path), "rrd": str(rec.rrd_path)}
