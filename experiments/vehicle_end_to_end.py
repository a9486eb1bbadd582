"""The end-to-end run of docs/validation.md: a design for the vehicle, checked elsewhere.

``python experiments/vehicle_end_to_end.py --trials ../shared/data/trials`` runs,
each as the command a user types (a subprocess of ``python -m toolbox``, its
``--json`` output parsed, its wall and CPU time measured):

1. ``sosmc identify`` on the zig-zags and turning circles (A01-A09) of the
   trials, ``--out VEHICLE.toml`` (skipped with ``--vehicle FILE``);
2. ``sosmc tune --profile engineering --vehicle VEHICLE.toml --seed S --json``:
   scenarios fitted to the vehicle (the reference and durations to the box's
   slowest plant, the disturbance to what that plant holds with ``hold_share``
   of its rudder), the design tuned over the box around it and certified on
   fresh plants of that box (``--disturbance-scale LO HI`` sets the box's
   disturbance range instead, through ``--config``);
3. ``sosmc validate --from-run <the tuning run> --plant PLANT --json`` at the
   design speed and at each ``--speeds`` value (``--speed``): the design on a
   plant the toolbox did not build (default: the independent 6-DOF REMUS
   100-class model of ``experiments/plants/remus100_6dof.py``),

and prints the tables of docs/validation.md ("The end-to-end run"). ``--out
FILE`` keeps every command's JSON and timing in one file.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
SIX_DOF = HERE / "plants" / "remus100_6dof.py"
FIT_TRIALS = "A0[1-9]_*"  # the zig-zags and turning circles
SCALES = (0.5, 1.0, 1.5, 2.0)  # disturbance factors of the capability table
#: (metric, column, decimals) of the table: identified plant (simulate) / other (validate).
COLUMNS = (
    ("overshoot_pct", "overshoot %", 2),
    ("final_max_abs_error_deg", "max abs e last 10 s, deg", 3),
    ("final_rudder_p2p_excess_deg", "rudder p2p beyond need, deg", 2),
    ("rudder_rate_rms_deg_s", "RMS rudder rate, deg/s", 2),
)


def run(argv: list[str]) -> tuple[dict[str, Any], float, float]:
    """``python -m toolbox ARGV``: its JSON output, wall time (s), CPU time (s)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "toolbox", *argv], capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        raise SystemExit(f"sosmc {' '.join(argv)}: exit {done.returncode}: {done.stderr.strip()}")
    return json.loads(done.stdout), wall, cpu


def fit_trials(folder: Path) -> list[str]:
    """The zig-zag and turning-circle trials of ``folder`` (bag folders)."""
    found = sorted(p for p in folder.glob(FIT_TRIALS) if p.is_dir())
    if not found:
        raise SystemExit(f"--trials {folder}: no trial folder matching {FIT_TRIALS}")
    return [str(p) for p in found]


def identify(args: argparse.Namespace, record: dict[str, Any]) -> Path:
    """The vehicle file: ``--vehicle``, or identified from the trials."""
    if args.vehicle is not None:
        return Path(args.vehicle)
    if args.trials is None:
        raise SystemExit("give --vehicle FILE or --trials DIR")
    out = Path(args.workdir) / "vehicle.toml"
    argv = ["identify", *fit_trials(Path(args.trials)), "--out", str(out), "--json"]
    if args.structure:
        argv += ["--structure", args.structure]
    data, wall, cpu = run(argv)
    record["identify"] = {"wall_s": wall, "cpu_s": cpu, "structure": data.get("structure")}
    return out


def capability(vehicle: Path, speeds: tuple[float, ...]) -> list[dict[str, Any]]:
    """What the vehicle can do at each speed (the file's lowest and ``speeds``): its
    full-rudder turn and the rudder holding the engineering disturbance x0.5 .. x2."""
    import toolbox
    from toolbox.identification.vehicle import apply_vehicle
    from toolbox.plant.model import SwayYawModel
    from toolbox.requirements.capability import holding, steady_turn

    cfg = apply_vehicle(toolbox.load_profile("engineering"), vehicle)
    rows = []
    for speed in sorted({cfg.uncertainty.speed_range[0], *speeds}):
        model = SwayYawModel.from_settings(replace(cfg.plant, speed=speed))
        full = steady_turn(model, model.delta_max)
        held = {f"x{k:g}": math.degrees(holding(model, cfg.disturbance, k).peak) for k in SCALES}
        rows.append({
            "speed": speed, "turn_rate_deg_s": math.degrees(full.turn_rate),
            "turn_accel_deg_s2": math.degrees(full.turn_accel), "holding_deg": held,
        })  # fmt: skip
    return rows


def box_config(args: argparse.Namespace) -> list[str]:
    """``--config BOX`` with ``--disturbance-scale`` (none without it).

    ``--vehicle`` sets the identified box (every identified coefficient in its 95 %
    interval, ``coefficient_box``; the rudder factor from ``Nuu_delta``'s; the
    speed range of the trials) and cuts the disturbance to what the box's slowest
    plant holds (``[simulation.fit] hold_share``); ``--disturbance-scale`` states
    the range instead.
    """
    if args.disturbance_scale is None:
        return []
    path = Path(args.workdir) / "box.toml"
    path.write_text(f"[uncertainty]\ndisturbance_scale = {list(args.disturbance_scale)!r}\n")
    return ["--config", str(path)]


def tune(args: argparse.Namespace, vehicle: Path, record: dict[str, Any]) -> dict[str, Any]:
    """``sosmc tune --profile engineering --vehicle V --seed S --json`` (and the box's
    disturbance range as the run recorded it)."""
    import tomllib

    argv = ["tune", "--profile", "engineering", "--vehicle", str(vehicle), *box_config(args)]
    argv += ["--seed", str(args.seed), "--json", "--logs", args.logs]
    data, wall, cpu = run(argv)
    record["tune"] = {"wall_s": wall, "cpu_s": cpu, "result": data}
    with open(Path(data["run_dir"]) / "config.toml", "rb") as f:
        unc = tomllib.load(f)["uncertainty"]
    record["box"] = {k: unc[k] for k in ("disturbance_scale", "speed_range", "rudder_scale")}
    return data


def validate(args: argparse.Namespace, res: dict[str, Any], record: dict[str, Any]) -> None:
    """The design on the identified plant (``sosmc simulate --from-run RUN --gains G``)
    and on the other plant (``sosmc validate --from-run RUN --plant P``), at the design
    speed and at each ``--speeds``."""
    gains = ",".join(repr(float(g)) for g in res["best"].values())
    config = str(Path(res["run_dir"]) / "config.toml")  # the fitted problem the run recorded
    record["simulate"], record["validate"] = [], []
    for speed in [None, *args.speeds]:
        at = ["--logs", args.logs, "--json"] + ([] if speed is None else ["--speed", str(speed)])
        argv = ["simulate", "--config", config, "--gains", gains, "--no-record", "--no-plot", *at]
        data, wall, cpu = run(argv)
        record["simulate"].append({"speed": speed, "wall_s": wall, "cpu_s": cpu, "result": data})
        design = ["--from-run", res["run_dir"]] if speed is None else ["--config", config]
        design += [] if speed is None else ["--gains", gains]
        data, wall, cpu = run(["validate", *design, "--plant", args.plant, *at])
        record["validate"].append({"speed": speed, "wall_s": wall, "cpu_s": cpu, "result": data})
        save(args, record)


def certify(args: argparse.Namespace, res: dict[str, Any], record: dict[str, Any]) -> None:
    """``sosmc certify --from-run RUN --gains G --seed S``: the certificate on another
    stream (``--certify-seed``; skipped without it)."""
    if args.certify_seed is None:
        return
    gains = ",".join(repr(float(g)) for g in res["best"].values())
    argv = ["certify", "--from-run", res["run_dir"], "--gains", gains, "--no-record"]
    argv += ["--seed", str(args.certify_seed), "--json", "--logs", args.logs]
    data, wall, cpu = run(argv)
    record["certify"] = {"wall_s": wall, "cpu_s": cpu, "result": data}


def save(args: argparse.Namespace, record: dict[str, Any]) -> None:
    """``--out``: everything so far (written after every step, so an interrupted run
    keeps what it measured)."""
    if args.out:
        Path(args.out).write_text(json.dumps(record, indent=1, default=str) + "\n")


def report(record: dict[str, Any]) -> None:
    """The tables of docs/validation.md."""
    res = record["tune"]["result"]
    cert = res["certificate"]
    print(f"design {res['best']}, J in sample {res['cost']:.4g} deg; box {record.get('box')}")
    print(f"deployable {res['deployable']}: {res['deployable_reasons']}")
    if "certify" in record:
        other = record["certify"]["result"]
        other = other.get("certificate", other)
        print(
            f"certify --seed {other['seed']}: {other['violations']} of {other['plants']} plants "
            f"violate, bound {other['violation_rate_upper']:.4f}, deployable {other['deployable']}"
        )
    print(
        f"certificate: {cert['violations']} of {cert['plants']} plants violate "
        f"({cert['cases']} cases), bound {cert['violation_rate_upper']:.4f} at "
        f"{cert['confidence']:g} (epsilon {cert['epsilon']:g}), certified {cert.get('certified')}"
    )
    print("\n| speed m/s | set point | " + " | ".join(c[1] for c in COLUMNS) + " | met |")
    print("|---|---|" + "---|" * (len(COLUMNS) + 1))
    for sim, val in zip(record["simulate"], record["validate"], strict=True):
        pairs = zip(sim["result"]["scenarios"], val["result"]["scenarios"], strict=True)
        for a, b in pairs:
            cells = [f"{a[key]:.{d}f} / {b[key]:.{d}f}" for key, _, d in COLUMNS]
            met = f"{a['requirements_met']} / {b['requirements_met']}"
            head = f"{sim['result']['speed']:g} | {a['name']} ({a['command_deg']:g} deg)"
            print(f"| {head} | " + " | ".join(cells) + f" | {met} |")
    print("\n| speed m/s | full-rudder turn deg/s | deg/s^2 | " + " | ".join(
        f"holding x{k:g} deg" for k in SCALES) + " |")  # fmt: skip
    print("|---|---|---|" + "---|" * len(SCALES))
    for c in record["capability"]:
        held = " | ".join(f"{c['holding_deg'][f'x{k:g}']:.1f}" for k in SCALES)
        turn = f"{c['turn_rate_deg_s']:.2f} | {c['turn_accel_deg_s2']:.2f}"
        print(f"| {c['speed']:.3g} | {turn} | {held} |")
    print("\n| command | wall s | CPU s |\n|---|---|---|")
    for name in ("identify", "tune", "certify"):
        if name in record:
            print(f"| {name} | {record[name]['wall_s']:.1f} | {record[name]['cpu_s']:.1f} |")
    for kind in ("simulate", "validate"):
        for one in record[kind]:
            at = one["result"]["speed"]
            print(f"| {kind} at {at:g} m/s | {one['wall_s']:.1f} | {one['cpu_s']:.1f} |")


def main() -> None:
    """Run the steps, or with ``--report FILE`` print the tables of a saved record."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", help="the trials' folder (identify on A01-A09)")
    parser.add_argument("--vehicle", help="a vehicle file (skips identify)")
    parser.add_argument("--structure", help="identify this structure only (no selection)")
    parser.add_argument("--seed", type=int, default=0, help="tune's --seed")
    plant = f"{os.path.relpath(SIX_DOF)}:make_plant"
    parser.add_argument("--plant", default=plant, help="validate's --plant")
    parser.add_argument(
        "--speeds", type=float, nargs="*", default=[1.0, 2.0],
        help="validate also at these speeds (m/s)",
    )  # fmt: skip
    parser.add_argument(
        "--disturbance-scale", type=float, nargs=2,
        help="the box's factor on the disturbance (default: what --vehicle's fit leaves)",
    )  # fmt: skip
    parser.add_argument("--certify-seed", type=int, help="certify the design again on this seed")
    parser.add_argument("--logs", default="logs", help="folder of the runs")
    parser.add_argument("--workdir", default="logs", help="where the identified vehicle goes")
    parser.add_argument("--out", help="write every command's JSON and timing here")
    parser.add_argument("--report", help="print the tables of a record --out saved, run nothing")
    args = parser.parse_args()
    if args.report:
        report(json.loads(Path(args.report).read_text()))
        return
    record: dict[str, Any] = {"cpu": platform.processor() or platform.machine()}
    record["load_before"] = os.getloadavg()
    vehicle = identify(args, record)
    record["vehicle"] = str(vehicle)
    record["capability"] = capability(vehicle, (1.0, 1.3, 1.5, 2.0))
    res = tune(args, vehicle, record)
    save(args, record)
    validate(args, res, record)
    certify(args, res, record)
    record["load_after"] = os.getloadavg()
    save(args, record)
    report(record)


if __name__ == "__main__":
    main()
