"""One controller's step responses as a result object (what ``sosmc simulate`` reports).

::

    import toolbox
    res = toolbox.simulate(controller="pid", scenarios="all")
    res.to_frame()                      # one row of metrics per scenario
    res.trajectories[0].to_frame()      # the traces of the first scenario
    res.to_dict()                       # what `sosmc simulate --json` prints

The command only adds the recording (run folder, plot) and formats this object.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from toolbox.config import Config, require_config
from toolbox.config_io import require_seed
from toolbox.control.arguments import one_row
from toolbox.control.settings import CONTROLLERS
from toolbox.errors import ConfigError
from toolbox.paths import as_path
from toolbox.requirements import (
    REQUIREMENTS,
    RequirementReport,
    evaluate_on_plant,
    reported_need,
    summary,
)
from toolbox.sim.closed_loop import Trajectories
from toolbox.sim.setup import ClosedLoop, build_closed_loop, check_trace_memory, scenario_names
from toolbox.sim.stacked import simulate_scenarios

if TYPE_CHECKING:
    import pandas as pd


def select_scenarios(
    available: Mapping[str, Any], configured: tuple[str, ...], choice: Any
) -> tuple[str, ...]:
    """``None`` -> the configured list; ``"all"`` -> every available one; a known name ->
    that one; a list of distinct known names -> those (a one-line error otherwise)."""
    if choice is None:
        return configured
    if choice == "all":
        return tuple(dict.fromkeys([*configured, *available]))
    if isinstance(choice, str) and choice not in available:
        raise ConfigError(f"unknown scenario '{choice}' (allowed: all, {', '.join(available)})")
    return scenario_names(available, choice)


@dataclass(frozen=True)
class SimulationResult:
    """Step responses of one set of gains over the scenarios of a config.

    Attributes
    ----------
    controller : str
        Law name (``sosmc``, ``fosmc``, ``pid``).
    gains : dict of str to float
        The simulated gains by the law's gain names.
    seed : int
        Seed of the sensor noise.
    rows : tuple of dict
        Per scenario: ``name``, ``command_deg``, ``diverged``, every metric of
        :data:`toolbox.sim.metrics.METRIC_NAMES` (deg, s, %), and the rudder's
        ``holding_rudder_p2p_deg`` (the peak-to-peak holding the heading against the
        disturbance needs, :func:`toolbox.requirements.reported_need`: the nonlinear
        plant's with ``p2p_basis = "excess_exact"``, else the linear one) and
        ``final_rudder_p2p_excess_deg`` (``final_rudder_p2p_deg`` minus it: the
        limit-cycle and noise part; negative when the rudder moves less than the
        disturbance needs).
    trajectories : list of Trajectories
        The traces, one per scenario (batch of one candidate).
    loop : ClosedLoop
        The closed loop that produced them (plant, law, inputs, config).
    """

    controller: str
    gains: dict[str, float]
    seed: int
    rows: tuple[dict[str, Any], ...]
    trajectories: list[Trajectories]
    loop: ClosedLoop

    @property
    def config(self) -> Config:
        """The effective configuration."""
        return self.loop.config

    @property
    def requirements(self) -> RequirementReport:
        """The ``[requirements]`` of these gains over the scenarios (batch of one)."""
        rows = [_batch_of_one(row) for row in self.rows]
        return evaluate_on_plant(
            self.config.requirements, rows, self.loop.model, self.config.disturbance
        )

    @property
    def mean_rmse_deg(self) -> float:
        """Mean over the scenarios of the heading-error RMSE, deg (J without the effort term)."""
        return float(np.mean([row["rmse_deg"] for row in self.rows]))

    def to_dict(self) -> dict[str, Any]:
        """Plain values, as ``sosmc simulate --json`` prints them (without the run paths);
        ``deployable`` covers the simulated (nominal) plant only, as
        ``deployable_basis`` says."""
        model = self.loop.model
        return {
            "controller": self.controller,
            "gains": dict(self.gains),
            "coefficients": model.coefficients.name,
            "speed": model.speed,
            "seed": self.seed,
            "scenarios": [
                {**row, "requirements_met": bool(self._scenario_met(row))} for row in self.rows
            ],
            "mean_rmse_deg": self.mean_rmse_deg,
            **self.requirements_summary(),
            "deployable_basis": self.deployable_basis(),
        }

    def deployable_basis(self) -> str:
        """Which plants ``deployable`` covers: this one plant (the nominal one of the
        config) on this noise seed, not the ``[uncertainty]`` box of a certificate."""
        model = self.loop.model
        return (
            f"nominal plant only ({model.coefficients.name} at {model.speed:g} m/s, noise "
            f"seed {self.seed}); sosmc certify and sosmc tune certify a design on fresh "
            "plants of the [uncertainty] box"
        )

    def requirements_summary(self) -> dict[str, Any]:
        """``requirements_mode``, ``requirements`` (worst over the scenarios),
        ``deployable`` and ``deployable_reasons`` (:func:`toolbox.requirements.summary`)."""
        names = [row["name"] for row in self.rows]
        window = self.config.metrics.steady_window
        return summary(self.requirements, 0, window, names)

    def _scenario_met(self, row: Mapping[str, Any]) -> bool:
        """Every requirement met in this scenario (``requirements_met`` of its row)."""
        cfg = self.config
        rep = evaluate_on_plant(
            cfg.requirements, [_batch_of_one(row)], self.loop.model, cfg.disturbance
        )
        return bool(rep.feasible[0])

    def to_frame(self) -> pd.DataFrame:
        """One row per scenario (index ``name``), the metrics as columns."""
        import pandas as pd

        return pd.DataFrame(list(self.rows)).set_index("name")

    def gains_text(self) -> str:
        """``lam=0.5, mu1=0.5, ...`` for titles and headers."""
        return ", ".join(f"{k}={v:g}" for k, v in self.gains.items())

    def record(
        self,
        logs: str | os.PathLike[str] = "logs",
        config_path: str | None = None,
        plot: bool = True,
    ) -> dict[str, str | None]:
        """Write a run folder under ``logs``: MCAP, RRD, summary and the step-response PNG.

        ``plot=False`` skips the PNG (and the import of matplotlib). The PNG is
        drawn in a forked process while this one writes the recordings
        (:mod:`toolbox.sim.background`), then moved into the run folder. Returns
        the paths ``run_dir``, ``mcap``, ``rrd`` and ``plot`` (``None`` without a PNG).
        """
        from toolbox.config_io import to_dict
        from toolbox.recording.recorder import RunRecorder
        from toolbox.sim.background import Forked
        from toolbox.sim.record import record_trajectories

        name = self.loop.model.coefficients.name
        labels = {"controller": self.controller, "coefficients": name}
        draft = as_path(logs, "record: logs") / f".step_response-{os.getpid()}.png"
        png: Path | None = None
        job = Forked(lambda: self._plot(draft), "drawing step_response.png") if plot else None
        try:
            with RunRecorder.create(
                logs, "simulation", to_dict(self.config), config_path=config_path,
                seed=self.seed, labels=labels,
            ) as rec:  # fmt: skip
                record_trajectories(rec, self.trajectories)
                per_scenario = {f"rmse_deg_{row['name']}": row["rmse_deg"] for row in self.rows}
                rec.set_metrics({"mean_rmse_deg": self.mean_rmse_deg, **per_scenario})
                if job is not None:
                    job.join()
                    png = rec.run_dir / "step_response.png"
                    os.replace(draft, png)
        finally:
            if job is not None:
                job.reap()
            with contextlib.suppress(OSError):  # never mask the error that got us here
                draft.unlink(missing_ok=True)
        return {
            "run_dir": str(rec.run_dir), "mcap": str(rec.mcap_path),
            "rrd": str(rec.rrd_path), "plot": None if png is None else str(png),
        }  # fmt: skip

    def _plot(self, path: Path) -> Path:
        """The step-response PNG of every scenario at ``path``."""
        from toolbox.sim.plots import plot_step_responses

        title = f"{self.controller} ({self.gains_text()}) on {self.loop.model.coefficients.name}"
        return plot_step_responses(self.trajectories, path, title)


def _batch_of_one(row: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """The requirement metrics of one scenario's row as a metrics dict of shape (1,)."""
    return {name: np.array([row[name]], dtype=float) for name in REQUIREMENTS}


def simulate(
    cfg: Config | None = None,
    controller: str | None = None,
    gains: ArrayLike | Mapping[str, float] | None = None,
    scenarios: str | Sequence[str] | None = None,
    seed: int | None = None,
) -> SimulationResult:
    """Simulate one controller over the scenarios of ``cfg``.

    Parameters
    ----------
    cfg : Config, optional
        Configuration (default: the built-in defaults).
    controller : str, optional
        ``sosmc``, ``fosmc`` or ``pid`` (default: ``[controller] kind``).
    gains : array_like, shape (G,), or mapping, optional
        Gains in the law's ``gain_names`` order, or by name (default: the configured
        gains); each within the gain range every command obeys
        (:func:`~toolbox.control.gains.gain_range`).
    scenarios : str or sequence of str, optional
        ``"all"``, one scenario name or a list of names (default: ``[simulation] scenarios``).
    seed : int, optional
        Noise seed (default: ``[simulation] seed``).

    Raises
    ------
    ConfigError
        A bad argument (one line naming it), or traces that would not fit in memory;
        before anything is simulated.
    """
    cfg = effective_config(require_config(cfg, "simulate"), controller, scenarios, seed)
    check_trace_memory(cfg, 1)
    loop = build_closed_loop(cfg)
    g = loop.default_gains[None, :] if gains is None else one_row(loop.law, gains, "simulate")
    loop = replace(loop, config=with_gains(cfg, loop.law.name, loop.law.gain_names, g[0]))
    trajs = simulate_scenarios(loop, g)
    holding = reported_need(cfg.requirements, loop.model, cfg.disturbance)
    rows = []
    for tr, metrics in zip(trajs, loop.metrics(trajs), strict=True):
        row: dict[str, Any] = {
            "name": tr.signals.name,
            "command_deg": tr.signals.command_deg,
            "diverged": bool(tr.diverged[0]),
        }
        row.update({k: float(v[0]) for k, v in metrics.items()})
        row["holding_rudder_p2p_deg"] = holding
        row["final_rudder_p2p_excess_deg"] = row["final_rudder_p2p_deg"] - holding
        rows.append(row)
    named = dict(zip(loop.law.gain_names, g[0].tolist(), strict=True))
    return SimulationResult(loop.law.name, named, cfg.simulation.seed, tuple(rows), trajs, loop)


def effective_config(cfg: Config, controller: str | None, scenarios: Any, seed: Any) -> Config:
    """``cfg`` with the controller, scenario choice and noise seed of a simulation
    written into it (``[controller] kind``, ``[simulation] scenarios``, ``seed``)."""
    if controller is not None and controller not in CONTROLLERS:
        raise ConfigError(f"unknown controller '{controller}' (allowed: {', '.join(CONTROLLERS)})")
    sim = cfg.simulation
    if seed is not None:
        require_seed("seed", seed)
        sim = replace(sim, seed=int(seed))
    sim = replace(sim, scenarios=select_scenarios(sim.available, sim.scenarios, scenarios))
    ctl = cfg.controller if controller is None else replace(cfg.controller, kind=controller)
    return replace(cfg, simulation=sim, controller=ctl)


def with_gains(cfg: Config, kind: str, names: tuple[str, ...], values: np.ndarray) -> Config:
    """``cfg`` whose ``[controller.<kind>]`` table holds ``values`` (in ``names`` order)."""
    table = getattr(cfg.controller, kind)
    named = {n: float(v) for n, v in zip(names, values, strict=True)}
    return replace(cfg, controller=replace(cfg.controller, **{kind: replace(table, **named)}))
