"""The figures of docs/validation.md, recomputed: run ``python experiments/validation_figures.py``.

1. The holding need from data (harmonic and low-pass estimates) against the
   model's, on the toolbox's plant, paper default gains and the engineering
   design, set points 1-4, noise seeds 0 and 1.
2. The engineering design on the toolbox's plant (``simulate``) and on the
   independent 6-DOF plant (``validate``), side by side, with wall times measured
   in this one process.
3. The 6-DOF plant against the shared trials: each trial's logged rudder command
   replayed through it from straight running, the yaw-rate fit
   ``100 (1 - ||r - r_hat|| / ||r - mean r||)`` (``--trials DIR``, default
   ``../shared/data/trials`` beside the checkout; skipped when absent).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import toolbox
from toolbox.profiles import load_profile
from toolbox.requirements.need import holding_p2p, need_from_trace
from toolbox.validation import ToolboxPlant, validate
from toolbox.validation.loader import load_plant

DESIGN = [0.328, 0.439, 1.962, 0.221]
COLUMNS = ("rmse_deg", "final_max_abs_error_deg", "final_rudder_p2p_excess_deg")
SIX_DOF = Path(__file__).with_name("plants") / "remus100_6dof.py"
TRIALS = Path(__file__).resolve().parents[2] / "shared" / "data" / "trials"
REPLAYED = ("A02_zigzag10_U1.5", "A08_turn+15_U1.5", "A10_pullout10_U1.5", "A11_multisine_U1.5")


def need_table() -> None:
    """Estimated against modelled holding need, per design, seed and set point."""
    print("| design | seed | model deg | harmonic deg | low-pass deg | total p2p deg |")
    print("|---|---|---|---|---|---|")
    for label, profile, gains in (
        ("paper defaults", "paper", None),
        ("engineering", "engineering", DESIGN),
    ):
        cfg = load_profile(profile)
        for seed in (0, 1):
            res = toolbox.simulate(cfg, gains=gains, seed=seed)
            model = holding_p2p(res.loop.model, cfg.disturbance)
            window = cfg.metrics.steady_window
            est = {
                m: [
                    need_from_trace(tr.signals.t, tr.traces["delta"], window, m, 0.5).p2p_deg[0]
                    for tr in res.trajectories
                ]
                for m in ("harmonic", "lowpass")
            }
            p2p = [row["final_rudder_p2p_deg"] for row in res.rows]
            print(
                f"| {label} | {seed} | {model:.2f} | {_span(est['harmonic'])} | "
                f"{_span(est['lowpass'])} | {_span(p2p)} |"
            )


def six_dof_table() -> None:
    """The engineering design on both plants."""
    cfg = load_profile("engineering")
    t0 = time.perf_counter()
    sim = toolbox.simulate(cfg, gains=DESIGN)
    t1 = time.perf_counter()
    validate(ToolboxPlant.from_config(cfg), DESIGN, cfg)
    t2 = time.perf_counter()
    six = validate(load_plant(f"{SIX_DOF}:make_plant"), DESIGN, cfg)
    t3 = time.perf_counter()
    print("| set point | toolbox: RMSE | max abs e | excess | 6-DOF: RMSE | max abs e | excess |")
    print("|---|---|---|---|---|---|---|")
    for a, b in zip(sim.rows, six.rows, strict=True):
        cells = [
            a[k] for k in ("rmse_deg", "final_max_abs_error_deg", "final_rudder_p2p_excess_deg")
        ]
        cells += [
            b[k] for k in ("rmse_deg", "final_max_abs_error_deg", "final_rudder_p2p_excess_deg")
        ]
        print(f"| {a['command_deg']:g} deg | " + " | ".join(f"{c:.3g}" for c in cells) + " |")
    print(f"\ndeployable: toolbox plant {sim.to_dict()['deployable']}, 6-DOF {six.deployable}")
    for reason in six.to_dict()["deployable_reasons"]:
        print(f"  - {reason}")
    print(f"wall time: simulate {t1 - t0:.2f} s, validate toolbox plant {t2 - t1:.2f} s, "
          f"validate 6-DOF {t3 - t2:.2f} s")  # fmt: skip


def replay_table(trials: Path) -> None:
    """The 6-DOF plant driven by the trials' logged commands (CSV, 50 Hz)."""
    import pandas as pd

    from toolbox.validation.protocol import PlantStart

    plant = load_plant(f"{SIX_DOF}:make_plant")
    print("| trial | yaw-rate fit % | RMS error deg/s | peak r, trial / plant deg/s |")
    print("|---|---|---|---|")
    for name in REPLAYED:
        log = pd.read_csv(trials / f"{name}.csv")
        dt = float(log.t_s[1] - log.t_s[0])
        plant.reset(PlantStart(u=float(log.u_m_s[: int(5.0 / dt)].mean())))
        r_hat = []
        for command in log.delta_cmd_rad:
            r_hat.append(plant.output()["r"])
            plant.advance(dt, float(command))
        r, r_hat_a = log.r_rad_s.to_numpy(), np.array(r_hat)
        fit = 100.0 * (1.0 - np.linalg.norm(r - r_hat_a) / np.linalg.norm(r - r.mean()))
        rms = np.degrees(np.sqrt(np.mean((r - r_hat_a) ** 2)))
        peaks = np.degrees([np.abs(r).max(), np.abs(r_hat_a).max()])
        print(f"| {name} | {fit:.1f} | {rms:.3f} | {peaks[0]:.2f} / {peaks[1]:.2f} |")


def _span(values: list[float]) -> str:
    return f"{np.min(values):.2f}-{np.max(values):.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=Path, default=TRIALS, help="the shared trials' folder")
    args = parser.parse_args()
    need_table()
    print()
    six_dof_table()
    if args.trials.is_dir():
        print()
        replay_table(args.trials)


if __name__ == "__main__":
    main()
