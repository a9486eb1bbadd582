"""Bad input from the command line: one line on stderr, exit 2, no traceback, nothing written.

One parametrised case per family of bad input (and the ones that always passed):
unreadable configs, names too long for the file system, numbers at the edges of
the float range, output paths that cannot be written, requests that would
exhaust memory, tuning inputs that fail validation, and the checks every
command shares. Every case must fail before any work starts: the ``--logs``
folder is never created and a folder of recorded runs is left as it was. The
families of ``docs/configuration.md``, "Checks every command shares", each have
cases: checks before side effects, one range per quantity, absurd requests
(memory and time), faults of the file system and of recorded files.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import vehicle_toml

from toolbox.bench.synthetic import record_synthetic_run
from toolbox.cli import main

LONG = "x" * 300

G4 = "0.5,0.5,1.5,1.0"
#: Malformed bags and logs, vehicle files, foreign plants, certificates, exports and
#: manoeuvres (files of :func:`write_round_two`); ``{out}`` must not appear either.
ROUND_TWO: list[tuple[str, list[str], str]] = [
    ("bags", ["identify", "{tmp}/zero.mcap"], "zero.mcap: empty file (0 bytes)"),
    ("bags", ["identify", "{tmp}/cut.mcap"], "cut.mcap: not a readable ROS 2 bag"),
    ("bags", ["identify", "{tmp}/garbage.mcap"], "garbage.mcap: not a readable MCAP"),
    ("bags", ["identify", "{tmp}/wrong_type"], "/fins/command position: the message (std_"),
    ("bags", ["identify", "{tmp}/no_command"], "topic /fins/command (for delta_cmd) is not"),
    ("bags", ["identify", "{tmp}/short_bag"], "short_bag: empty trial (5 samples"),
    ("bags", ["identify", "{tmp}/constant_bag"], "position[rudder] (delta_cmd) is constant"),
    ("bags", ["identify", "{tmp}/nan_bag"], "angular.z (r) has 1 NaN or infinite"),
    ("bags", ["identify", "{tmp}/inf_bag"], "linear.x (u) has 1 NaN or infinite"),
    ("bags", ["identify", "{tmp}/swapped_bag"], "/nav/odometry: time stamps not increasing"),
    ("bags", ["identify", "{tmp}/gap_bag"], "/nav/odometry: gap of 0.62 s"),
    ("logs", ["identify", "{tmp}/empty.csv"], "empty.csv: not a readable CSV file"),
    ("logs", ["identify", "{tmp}/binary.csv"], "binary.csv: not a readable CSV file"),
    ("logs", ["identify", "{tmp}/text.csv"], "'abc' is not a number"),
    ("logs", ["identify", "{tmp}/same_stamp.csv"], "not increasing at sample 31"),
    ("logs", ["identify", "{tmp}/gap.csv"], "column t_s: gap of"),
    ("logs", ["identify", "{tmp}/inf.csv"], "column u_m_s (u) has 1 NaN or infinite"),
    ("logs", ["identify", "{tmp}/trial.csv"], "show no measurement noise"),
    ("logs", ["identify", "{tmp}/trial.csv", "--folds", "0"], "folds = 0"),
    ("logs", ["identify", "{tmp}/trial.csv", "--folds", "2"], "--folds 2: more folds than"),
    ("logs", ["identify", "{tmp}/trial.csv", "--mapping", "{tmp}/gap0.toml"], "gap_factor"),
    ("logs", ["identify", "{tmp}/at_rest.csv"], "surge speed u = 0 m/s at t = 0 s"),
    ("logs", ["identify", "{tmp}/reversing.csv"], "surge speed u = -1.5 m/s"),
    ("logs", ["compare-model", "{tmp}/vehicle.toml", "{tmp}/at_rest.csv"], "surge speed u = 0"),
    ("logs", ["identify", "{tmp}/in_ms.csv"], "or is the time column t_s in ms"),
    ("logs", ["identify", "{tmp}/good_bag", "--mapping", "{tmp}/text_field.toml"],
     "header.frame_id: the field holds 'ned', not a number"),
    ("logs", ["identify", "{tmp}/cut_run"], "(because"),
    ("vehicle", ["compare-model", "{tmp}/v_level.toml", "{tmp}/trial.csv"], "vehicle.level = 1.5"),
    ("vehicle", ["compare-model", "{tmp}/v_heavy.toml", "{tmp}/trial.csv"], "m = -30.48"),
    ("vehicle", ["compare-model", "{tmp}/v_nan.toml", "{tmp}/trial.csv"], "Nrr = nan"),
    ("vehicle", ["compare-model", "{tmp}/vehicle.toml", "{tmp}/cut.mcap"], "cut.mcap"),
    ("vehicle", ["compare-model", "{tmp}/vehicle.toml", "{tmp}/nan_bag"], "(r) has 1 NaN"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py"], "expected MODULE:FACTORY"),
    ("plant", ["validate", "--plant", "no_such_module_xyz:make"], "no module named"),
    ("plant", ["validate", "--plant", "{tmp}/syntax.py:make"], "raised SyntaxError"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:nothing"], "missing method reset"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:raises"], "raises() raised RuntimeError"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:exits"], "exits() raised SystemExit"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:nan_at_start", "--no-disturbance"],
     "psi = nan right after reset(start) of setpoint1"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:nan_later", "--no-disturbance"],
     "r = nan at t = 2 s of setpoint1"),
    ("plant", ["validate", "--plant", "{tmp}/plants.py:exits_in_advance", "--no-disturbance"],
     "advance() raised SystemExit"),
    ("certify", ["certify", "--gains", "nan,0.5,1.5,1"], "lam = nan"),
    ("certify", ["certify", "--gains", "0.5,0.5,1.5"], "sosmc takes 4 gains"),
    ("certify", ["certify", "--gains", G4, "--seed", "-1"], "--seed -1"),
    ("certify", ["certify", "--gains", G4, "--seed", str(2**70)], "--seed 1180591620717411303424"),
    ("certify", ["certify", "--gains", G4, "--plants", "5"], "--plants 5"),
    ("certify", ["certify", "--gains", G4, "--config", "{tmp}/eps0.toml"], "certificate.epsilon"),
    ("certify", ["certify", "--gains", G4, "--config", "{tmp}/conf1.toml"], "certificate.confid"),
    ("certify", ["certify", "--gains", G4, "--config", "{tmp}/plants_float.toml"],
     "certificate.plants = 90.5"),
    ("certify", ["certify", "--gains", G4, "--from-run", "nope"], "--from-run nope"),
    ("certify", ["certify", "--gains", G4, "--logs", "{ro}"], "cannot write"),
    ("export", ["export", "--out", "{tmp}/file"], "--out"),
    ("export", ["export", "--out", "{out}", "--command-rate-max", "nan"], "--command-rate-max"),
    ("export", ["export", "--out", "{out}", "--prefix", "1-bad"], "--prefix"),
    ("export", ["export", "--out", "{out}", "--config", "{tmp}/pid_ff.toml"], "feedforward"),
    ("manoeuvre", ["manoeuvre", "turn", "--hold", "5"], "--hold 5: only a pullout"),
    ("manoeuvre", ["manoeuvre", "turn", "--heading-change", "10"], "only a zigzag"),
    ("manoeuvre", ["manoeuvre", "turn", "--duration", "inf"], "--duration inf is out of range"),
    ("manoeuvre", ["manoeuvre", "pullout", "--hold", "100", "--duration", "20"],
     "--hold 100.0 is out of range (allowed: < --duration 20 s"),
    ("manoeuvre", ["manoeuvre", "pullout", "--duration", "20"], "--hold (default) 40.0"),
    ("manoeuvre", ["manoeuvre", "zigzag", "--rudder", "0"], "--rudder 0.0 is out of range"),
    ("manoeuvre", ["manoeuvre", "turn", "--vehicle", "{tmp}/v_nan.toml"], "Nrr = nan"),
    ("settings", ["simulate", "--config", "{tmp}/rate0.toml"], "prefilter.rate_max_deg_s"),
    ("settings", ["simulate", "--config", "{tmp}/basis.toml"], "requirements.p2p_basis"),
]  # fmt: skip

#: (family, argv, culprit the message names); ``{tmp}`` is a folder of prepared files,
#: ``{logs}`` a folder that must not appear, ``{runs}`` a folder of two recorded runs,
#: ``{ro}`` a folder that cannot be written, ``{cut}`` a run whose run.rrd has no footer.
CASES: list[tuple[str, list[str], str]] = [
    # a config that is not UTF-8 text, a folder, or missing
    ("binary config", ["simulate", "--config", "{tmp}/binary.toml"], "binary.toml"),
    ("binary config", ["conditions", "--config", "{tmp}/binary.toml"], "binary.toml"),
    ("binary config", ["tune", "--config", "{tmp}/binary.toml"], "binary.toml"),
    ("binary config", ["nomoto", "--config", "{tmp}/binary.toml"], "binary.toml"),
    ("binary config", ["campaign", "--quick", "--config", "{tmp}/binary.toml"], "binary.toml"),
    ("binary config", ["simulate", "--coefficients", "{tmp}/binary.toml"], "coefficient file"),
    ("binary config", ["conditions", "--envelope", "{tmp}/binary.toml"], "envelope file"),
    ("config folder", ["simulate", "--config", "{tmp}/folder"], "is a folder"),
    ("missing config", ["simulate", "--config", "{tmp}/missing.toml"], "missing.toml"),
    ("invalid toml", ["simulate", "--config", "{tmp}/invalid.toml"], "invalid TOML"),
    # names and paths too long for the file system
    ("long name", ["simulate", "--config", f"{{tmp}}/{LONG}.toml"], "too long"),
    ("long name", ["simulate", "--coefficients", f"{{tmp}}/{LONG}.toml"], "too long"),
    ("long name", ["simulate", "--coefficients", LONG], "coefficient set"),
    ("long name", ["conditions", "--envelope", f"{{tmp}}/{LONG}.toml"], "too long"),
    ("long name", ["simulate", "--logs", f"{{tmp}}/{LONG}"], "--logs"),
    ("long name", ["tune", "--logs", f"{{tmp}}/{LONG}"], "--logs"),
    (
        "long name",
        ["query", "--topic", "/controller/state", "--csv", f"{{tmp}}/{LONG}.csv"],
        "--csv",
    ),
    ("long name", ["campaign", "--quick", "--out", f"{{tmp}}/{LONG}"], "--out"),
    ("long name", ["replay", LONG], "run xxx"),
    ("long name", ["query", "--topic", "/controller/state", "--run", LONG], "run xxx"),
    ("long name", ["compare-runs", LONG, "{run1}"], "run xxx"),
    ("long name", ["runs", "--logs", LONG], "--logs"),
    ("long path", ["simulate", "--logs", "{tmp}/" + "/".join(["y" * 200] * 30)], "too long"),
    # numbers at the edges of the float range that pass the option's range check
    ("float edge", ["simulate", "--speed", "1e-300"], "--speed"),
    ("float edge", ["simulate", "--config", "{tmp}/slow_rate.toml"], "controller.rate_hz"),
    ("float edge", ["bench", "--repeats", "1000000000"], "--repeats"),
    ("float edge", ["nomoto", "--speed", "1e-300"], "--speed"),
    ("float edge", ["simulate", "--speed", "1e300"], "--speed"),
    ("float edge", ["simulate", "--gains", "1e-300,0.5,1.5,1"], "lam"),
    ("float edge", ["simulate", "--gains", "1e300,1e300,1e300,1e300"], "lam"),
    ("float edge", ["simulate", "--controller", "pid", "--gains", "1e300,0,0"], "kp"),
    ("float edge", ["conditions", "--gains", "1e-300,1e-300,1e-300,1e-300"], "lam"),
    ("float edge", ["conditions", "--gains", "1e300,1e300,1e300,1e300"], "lam"),
    ("float edge", ["conditions", "--gains", "inf,1,1,1"], "lam"),
    ("float edge", ["simulate", "--gains", "nan,1,1,1"], "lam"),
    ("float edge", ["query", "--topic", "/controller/state", "--end", "1e300"], "end"),
    ("float edge", ["query", "--topic", "/controller/state", "--start=-1e300"], "start"),
    (
        "float edge",
        ["query", "--topic", "/controller/state", "--start", "0", "--end", "inf"],
        "end",
    ),
    # output paths that are folders, files or in missing folders, checked up front
    ("output path", ["query", "--topic", "/controller/state", "--csv", "{tmp}/folder"], "--csv"),
    (
        "output path",
        ["query", "--topic", "/controller/state", "--csv", "{tmp}/file/x.csv"],
        "--csv",
    ),
    (
        "output path",
        ["query", "--topic", "/controller/state", "--csv", "{tmp}/missing/x.csv"],
        "--csv",
    ),
    ("output path", ["campaign", "--quick", "--out", "{tmp}/file"], "--out"),
    ("output path", ["campaign", "--quick", "--out", "{tmp}/file/sub"], "--out"),
    ("output path", ["campaign", "--quick", "--report", "{tmp}/folder"], "--report"),
    ("output path", ["campaign", "--quick", "--report", "{tmp}/file/report.md"], "--report"),
    ("output path", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/folder"], "--out"),
    ("output path", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/missing/c.rrd"], "--out"),
    ("output path", ["simulate", "--logs", "{tmp}/file"], "--logs"),
    ("output path", ["tune", "--logs", "{tmp}/file/logs"], "--logs"),
    # requests that would exhaust memory, refused with the estimate
    ("memory", ["simulate", "--config", "{tmp}/tiny_dt.toml"], "simulation.dt"),
    ("memory", ["tune", "--config", "{tmp}/tiny_dt.toml"], "simulation.dt"),
    ("memory", ["conditions", "--config", "{tmp}/tiny_dt.toml"], "simulation.dt"),
    ("memory", ["bench", "--candidates", str(10**12)], "1000000000000 candidate"),
    ("memory", ["campaign", "--seeds", str(10**12)], "tuning tasks"),
    ("memory", ["campaign", "--workers", str(10**6)], "--workers"),
    ("memory", ["campaign", "--draws", str(10**12)], "1000000000000 candidate"),
    ("memory", ["bench", "--steps", str(10**12)], "1e+12 steps"),
    ("memory", ["bench", "--logging", "--samples", str(10**13)], "--samples"),
    # tuning inputs that fail validation leave no run folder
    ("tune validation", ["tune", "--optimizer", "nope"], "tuning.optimizer"),
    ("tune validation", ["tune", "--backend", "nope"], "backend"),
    ("tune validation", ["tune", "--budget", "0"], "tuning.budget"),
    ("tune validation", ["tune", "--population", "0"], "tuning.population"),
    ("tune validation", ["tune", "--population", "1"], "population = 1"),
    ("tune validation", ["tune", "--space", "nope"], "tuning.space"),
    ("tune validation", ["tune", "--controller", "pid", "--space", "paper"], "paper space"),
    ("tune validation", ["tune", "--config", "{tmp}/bad_gain.toml"], "kp"),
    # one rule for every command
    ("consistency", ["conditions", "--config", "{tmp}/inf_gain.toml"], "lam"),
    ("consistency", ["nomoto", "--config", "{tmp}/bad_gain.toml"], "kp"),
    ("consistency", ["simulate", "--config", "{tmp}/bad_gain.toml"], "kp"),
    ("consistency", ["query", "--topic", "/controller/state", "--scenario", "nope"], "nope"),
    ("consistency", ["compare-runs", "{run0}", "{run1}", "--scenario", "nope"], "nope"),
    ("consistency", ["simulate", "--coefficients", "{tmp}/missing.toml"], "missing.toml"),
    # always refused cleanly
    ("known", ["simulate", "--controller", "nope"], "--controller"),
    ("known", ["simulate", "--scenario", "nope"], "nope"),
    ("known", ["simulate", "--seed", "-1"], "seed"),
    ("known", ["simulate", "--gains", "1,2"], "--gains"),
    ("known", ["simulate", "--coefficients", "nope"], "nope"),
    ("known", ["query", "--topic", "/no/such"], "/no/such"),
    # checks that can be made from the inputs come before any run folder
    ("before side effects", ["tune", "--budget", "1"], "budget = 1"),
    ("before side effects", ["tune", "--population", "500", "--budget", "100"], "budget = 100"),
    (
        "before side effects",
        ["tune", "--controller", "pid", "--config", "{tmp}/kp_inf.toml"],
        "tuning.pid.kp_bounds",
    ),
    ("before side effects", ["tune", "--optimizer", "abc", "--budget", "10"], "budget = 10"),
    ("before side effects", ["pareto", "--budget", "30"], "budget = 30"),
    ("before side effects", ["campaign", "--quick", "--scheduler", "nonsense"], "--scheduler"),
    # one range per quantity, whichever face gives it
    ("one range", ["tune", "--controller", "pid", "--config", "{tmp}/kp_huge.toml"], "kp_bounds"),
    (
        "one range",
        ["tune", "--space", "reduced", "--config", "{tmp}/reduced_huge.toml"],
        "mu1_bounds x wt_bounds",
    ),
    ("one range", ["simulate", "--config", "{tmp}/penalty_inf.toml"], "objective.penalty"),
    ("one range", ["simulate", "--config", "{tmp}/long_window.toml"], "metrics.final_window"),
    ("one range", ["simulate", "--config", "{tmp}/slow_plant.toml"], "plant.speed"),
    (
        "one range",
        ["simulate", "--config", "{tmp}/scaled_disturbance.toml"],
        "uncertainty.disturbance_scale",
    ),
    (
        "one range",
        ["campaign", "--quick", "--config", "{tmp}/campaign_speeds.toml"],
        "campaign.uncertainty.speed_range",
    ),
    ("one range", ["simulate", "--config", "{tmp}/prefilter_inf.toml"], "omega"),
    ("one range", ["simulate", "--seed", str(2**70)], "seed"),
    ("one range", ["simulate", "--speed", "11"], "--speed"),
    ("one range", ["simulate", "--controller", "pid", "--gains", "1.5,0.3,2e6"], "kd"),
    ("one range", ["nomoto", "--config", "{tmp}/pid_kd_huge.toml"], "kd"),
    # absurd requests, refused from an estimate of memory or time
    ("absurd", ["tune", "--budget", str(10**20)], "budget = 100000000000000000000"),
    (
        "absurd",
        ["tune", "--budget", str(10**12), "--config", "{tmp}/history_limit.toml"],
        "history_limit = 100",
    ),
    ("absurd", ["pareto", "--budget", str(10**15)], "budget = 1000000000000000"),
    ("absurd", ["pareto", "--points", str(10**9)], "1000000002 runs"),
    ("absurd", ["pareto", "--points", "1"], "points = 1"),
    ("absurd", ["campaign", "--budget", str(10**15)], "tuning tasks"),
    (
        "absurd",
        ["campaign", "--seeds", "1000", "--budget", str(10**9), "--quick"],
        "12000 tuning tasks",
    ),
    # faults of the file system and of recorded files
    ("faults", ["simulate", "--logs", "{ro}"], "cannot write"),
    ("faults", ["tune", "--logs", "{ro}/sub"], "cannot write"),
    ("faults", ["query", "--topic", "/controller/state", "--csv", "{ro}/x.csv"], "cannot write"),
    ("faults", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/file"], "exists"),
    ("faults", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/dangling.rrd"], "exists"),
    ("faults", ["runs", "--logs", "{tmp}/file"], "is a file"),
    ("faults", ["query", "--topic", "/controller/state", "--logs", "{tmp}/file"], "is a file"),
    ("faults", ["replay", "latest", "--print", "--logs", "{cut}"], "no RRD footer"),
    # the commands of trial logs, vehicle files and the export
    ("new commands", ["identify", "{tmp}/trial.csv", "--out", "{tmp}/file"], "--out"),
    ("new commands", ["identify", "{tmp}/trial.csv", "--out", "{ro}/v.toml"], "cannot write"),
    ("new commands", ["identify", "{tmp}/trial.csv", "--name", ""], "--name"),
    ("new commands", ["identify", "{tmp}/constant.csv"], "is constant at 0 "),
    (
        "new commands",
        ["compare-model", "{tmp}/vehicle.toml", "{tmp}/trial.csv", "--plots", "{tmp}/file"],
        "--plots",
    ),
    (
        "new commands",
        ["compare-model", "{tmp}/vehicle.toml", "{tmp}/trial.csv", "--plots", "{ro}/p"],
        "cannot write",
    ),
    (
        "new commands",
        ["compare-model", "{tmp}/v_rudder90.toml", "{tmp}/trial.csv", "--no-plots"],
        "rudder_max_deg",
    ),
    (
        "new commands",
        ["compare-model", "{tmp}/v_slow_servo.toml", "{tmp}/trial.csv", "--no-plots"],
        "rudder_time_constant",
    ),
    (
        "new commands",
        ["compare-model", "{tmp}/v_speeds.toml", "{tmp}/trial.csv", "--no-plots"],
        "vehicle.speed_range",
    ),
    (
        "new commands",
        ["compare-model", "{tmp}/v_negative_inertia.toml", "{tmp}/trial.csv", "--no-plots"],
        "Izz = -3.45",
    ),
    ("new commands", ["simulate", "--vehicle", "{tmp}/v_negative_inertia.toml"], "Izz = -3.45"),
    ("new commands", ["simulate", "--coefficients", "{tmp}/negative_inertia.toml"], "Izz = -3.45"),
    (
        "new commands",
        ["export", "--out", "{tmp}/x", "--coefficients", "{tmp}/negative_inertia.toml"],
        "Izz = -3.45",
    ),
    ("new commands", ["simulate", "--coefficients", "{tmp}/nan_mass.toml"], "m = nan"),
    ("new commands", ["nomoto", "--coefficients", "{tmp}/no_rudder.toml"], "Nuu_delta = 0"),
    ("new commands", ["simulate", "--coefficients", "{tmp}/flipped_rudder.toml"], "C3 = -"),
    (
        "new commands",
        ["manoeuvre", "zigzag", "--heading-change", "0"],
        "--heading-change 0.0 is out of range",
    ),
    (
        "new commands",
        ["manoeuvre", "pullout", "--hold", "1e9"],
        "--hold 1000000000.0 is out of range",
    ),
    ("new commands", ["manoeuvre", "turn", "--seed", "-1"], "--seed"),
    ("new commands", ["manoeuvre", "turn", "--logs", "{ro}"], "cannot write"),
    ("new commands", ["export", "--out", "{ro}/x"], "cannot write"),
    *ROUND_TWO,
]

#: Commands that read runs: ``--logs`` is the recorded runs, left untouched.
READERS = ("query", "compare-runs", "replay", "runs")
#: Commands without ``--logs``.
NO_LOGS = ("nomoto", "conditions", "bench", "identify")


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The prepared inputs: bad configs, a file, a folder, two recorded runs."""
    root = tmp_path_factory.mktemp("inputs")
    (root / "binary.toml").write_bytes(b"\xff\xfe\x00\x81 = 1\n")
    (root / "invalid.toml").write_text("[plant\n")
    (root / "tiny_dt.toml").write_text("[simulation]\ndt = 1e-300\n")
    (root / "slow_rate.toml").write_text("[controller]\nrate_hz = 1e-300\n")
    (root / "bad_gain.toml").write_text("[controller.pid]\nkp = -1.0\n")
    (root / "inf_gain.toml").write_text("[controller.sosmc]\nlam = inf\n")
    (root / "file").write_text("a file\n")
    (root / "folder").mkdir()
    (root / "dangling.rrd").symlink_to(root / "missing" / "x.rrd")
    for name, text in CONFIGS.items():
        (root / name).write_text(text)
    write_trials_and_vehicles(root)
    write_round_two(root)
    runs = root / "runs"
    for seed in (1, 2):
        record_synthetic_run(runs, ["setpoint1"], duration=1.0, seed=seed)
    cut = record_synthetic_run(root / "cut", ["setpoint1"], duration=1.0, seed=3)
    cut.rrd_path.write_bytes(rrd_without_footer(root / "unfinished.rrd"))
    return root


#: Config files of the cases above, by name.
CONFIGS = {
    "kp_inf.toml": "[tuning.pid]\nkp_bounds = [0.1, inf]\n",
    "kp_huge.toml": "[tuning.pid]\nkp_bounds = [0.1, 1e300]\n",
    "reduced_huge.toml": "[tuning]\nmu1_bounds = [1.0, 1e6]\nwt_bounds = [1.0, 1e6]\n",
    "penalty_inf.toml": "[objective]\npenalty = inf\n",
    "long_window.toml": "[metrics]\nfinal_window = 1e9\n",
    "slow_plant.toml": "[plant]\nspeed = 1e-4\n",
    "scaled_disturbance.toml": "[disturbance]\namplitude = 0.5\n[uncertainty]\n"
    "disturbance_scale = [0.0, 3.0]\n",
    "campaign_speeds.toml": "[campaign.uncertainty]\nspeed_range = [0.5, 20.0]\n",
    "prefilter_inf.toml": "[simulation.prefilter]\nenabled = true\nomega = inf\n",
    "pid_kd_huge.toml": "[controller.pid]\nkd = 2e6\n",
    "history_limit.toml": "[tuning]\nhistory_limit = 100\n",
}


def write_trials_and_vehicles(root: Path) -> None:
    """A trial CSV (a consistent turn) and a constant one; coefficient and vehicle files,
    sound and broken."""
    from importlib import resources

    n, dt = 200, 0.02
    t = np.arange(n) * dt
    r = 0.1 * np.minimum(t, 1.0)
    cmd = np.radians(10.0) * np.minimum(t / 0.5, 1.0)
    columns = {
        "t_s": t, "u_m_s": np.full(n, 1.5), "v_m_s": -0.05 * np.minimum(t, 1.0), "r_rad_s": r,
        "psi_rad": np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * dt)]),
        "delta_cmd_rad": cmd, "delta_rad": 0.98 * cmd,
    }  # fmt: skip
    rows = ["," + ",".join(columns)]
    for name, values in (("trial.csv", columns), ("constant.csv", {**columns, "r_rad_s": 0 * r})):
        rows = [",".join(values)] + [",".join(repr(float(v[k])) for v in values.values())
                                     for k in range(n)]  # fmt: skip
        (root / name).write_text("\n".join(rows) + "\n")
    remus = resources.files("toolbox.plant.data").joinpath("remus100.toml").read_text()
    for name, old, new in (
        ("negative_inertia.toml", "Izz = 3.45", "Izz = -3.45"),
        ("nan_mass.toml", "m = 30.48", "m = nan"),
        ("no_rudder.toml", "Nuu_delta = -6.15", "Nuu_delta = 0.0"),
        ("flipped_rudder.toml", "Nuu_delta = -6.15", "Nuu_delta = 6.15"),
    ):
        (root / name).write_text(remus.replace(old, new))
    for name, old, new in (
        ("vehicle.toml", "", ""),
        ("v_negative_inertia.toml", "Izz = 3.45", "Izz = -3.45"),
        ("v_rudder90.toml", "rudder_max_deg = 15.0", "rudder_max_deg = 90.0"),
        ("v_slow_servo.toml", "time_constant = 0.1", "time_constant = 50.0"),
        ("v_speeds.toml", "speed_range = [1.0, 2.0]", "speed_range = [0.0, 50.0]"),
    ):
        text = vehicle_toml()
        (root / name).write_text(text.replace(old, new, 1) if old else text)


def write_round_two(root: Path) -> None:
    """The files of :data:`ROUND_TWO`: bags and CSVs damaged each one way, vehicle
    files, a module of foreign plants and configs."""
    from test_trials import motion, write_bag, write_csv

    m = motion()
    (root / "zero.mcap").write_bytes(b"")
    good = write_bag(root / "good_bag", m)
    data = next(good.glob("*.mcap")).read_bytes()
    (root / "cut.mcap").write_bytes(data[: len(data) // 2])
    (root / "garbage.mcap").write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    write_odd_bag(root / "wrong_type", m, wrong="/fins/command")
    write_odd_bag(root / "no_command", m, drop="/fins/command")
    write_bag(root / "short_bag", motion(n=5))
    write_bag(root / "constant_bag", dict(m, delta_cmd=0 * m["t"], delta=0 * m["t"]))
    k = np.arange(m["t"].size)
    write_bag(root / "nan_bag", dict(m, r=np.where(k == 50, np.nan, m["r"])))
    inf = dict(m, u=np.where(k == 70, np.inf, m["u"]))
    write_bag(root / "inf_bag", inf)
    write_bag(root / "swapped_bag", m, swap=True)
    write_bag(root / "gap_bag", m, gap=True)
    (root / "empty.csv").write_text("")
    (root / "binary.csv").write_bytes(b"\xff\xfe\x00\x81garbage\n")
    rows = (root / "trial.csv").read_text().splitlines()
    cells = rows[41].split(",")
    rows[41] = ",".join([*cells[:3], "abc", *cells[4:]])
    (root / "text.csv").write_text("\n".join(rows) + "\n")
    write_csv(root / "same_stamp.csv", dict(m, t=np.where(k == 31, m["t"][30], m["t"])))
    keep = (m["t"] < 0.99) | (m["t"] > 1.8)
    write_csv(root / "gap.csv", {k: v[keep] for k, v in m.items()})
    write_csv(root / "inf.csv", inf)
    noisy = dict(m, r=m["r"] + np.random.default_rng(0).normal(0.0, 1e-3, m["t"].size))
    write_csv(root / "at_rest.csv", dict(noisy, u=0 * m["u"]))
    write_csv(root / "reversing.csv", dict(noisy, u=-m["u"]))
    write_csv(root / "in_ms.csv", dict(m, t=1000 * m["t"]))
    (root / "text_field.toml").write_text('[bag.u]\nfield = "header.frame_id"\n')
    cut = record_synthetic_run(root / "cut_runs", ["setpoint1"], duration=10.0, chunk_size=8192)
    data = cut.mcap_path.read_bytes()
    cut.mcap_path.write_bytes(data[: len(data) // 2])
    shutil.move(cut.run_dir, root / "cut_run")
    vehicle = (root / "vehicle.toml").read_text()
    for name, old, new in (("v_level.toml", "level = 0.95", "level = 1.5"),
                           ("v_heavy.toml", "m = 30.48", "m = -30.48"),
                           ("v_nan.toml", "Nrr = -94.0", "Nrr = nan")):  # fmt: skip
        (root / name).write_text(vehicle.replace(old, new, 1))
    (root / "plants.py").write_text(PLANTS)
    (root / "syntax.py").write_text("def make(:\n")
    for name, text in (
        ("gap0.toml", "gap_factor = 0.0\n"),
        ("eps0.toml", "[certificate]\nepsilon = 0.0\n"),
        ("conf1.toml", "[certificate]\nconfidence = 1.0\n"),
        ("plants_float.toml", "[certificate]\nplants = 90.5\n"),
        ("pid_ff.toml", '[controller]\nkind = "pid"\n[controller.pid]\nfeedforward = "yes"\n'),
        ("rate0.toml", "[simulation.prefilter]\nenabled = true\nrate_max_deg_s = 0.0\n"),
        ("basis.toml", '[requirements]\np2p_basis = "exact"\n'),
    ):
        (root / name).write_text(text)


def write_odd_bag(path: Path, m: dict[str, np.ndarray], drop: str = "", wrong: str = "") -> Path:
    """A rosbag2 of motion ``m`` without the topic ``drop`` and with ``wrong`` carrying
    ``std_msgs/msg/String`` (the odometry as :func:`test_trials.write_bag` writes it)."""
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore
    from test_trials import write_bag

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    source = write_bag(path.with_name(path.name + "_source"), m)
    with Reader(source) as reader, Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for c in reader.connections:
            if c.topic != drop:
                msgtype = "std_msgs/msg/String" if c.topic == wrong else c.msgtype
                conns[c.id] = (w.add_connection(c.topic, msgtype, typestore=ts), msgtype)
        for c, stamp, raw in reader.messages():
            if c.id in conns:
                conn, msgtype = conns[c.id]
                if msgtype != c.msgtype:
                    raw = ts.serialize_cdr(T[msgtype](data="x"), msgtype)
                w.write(conn, stamp, raw)
    shutil.rmtree(source)
    return path


#: Plants for ``validate --plant {tmp}/plants.py:NAME``: broken in one way each.
PLANTS = """
import math, sys

class Plant:
    def __init__(self, bad=None, at=0):
        self.bad, self.at, self.k = bad, at, 0
    def reset(self, start):
        self.psi, self.r, self.k = start.psi, start.r, 0
    def advance(self, dt, delta_c):
        self.r += dt * (0.8 * delta_c - self.r)
        self.psi += dt * self.r
        self.k += 1
    def output(self):
        out = {"psi": self.psi, "r": self.r, "v": 0.0}
        return {**out, **self.bad} if self.bad and self.k >= self.at else out

class ExitsInAdvance(Plant):
    def advance(self, dt, delta_c):
        sys.exit(3)

def nothing(): return None
def raises(): raise RuntimeError("boom")
def exits(): sys.exit(0)
def nan_at_start(): return Plant({"psi": math.nan})
def nan_later(): return Plant({"r": math.nan}, at=200)
def exits_in_advance(): return ExitsInAdvance()
"""


def rrd_without_footer(path: Path) -> bytes:
    """The bytes of a Rerun recording whose writer stopped before its footer (a
    killed process: every message flushed, no manifest)."""
    import rerun as rr

    rec = rr.RecordingStream("auv-sosmc-toolbox", recording_id="cut")
    rec.save(str(path))
    rec.send_columns(
        "/signals/x",
        indexes=[rr.TimeColumn("time", duration=[0.0, 0.1])],
        columns=rr.Scalars.columns(scalars=[1.0, 2.0]),
    )
    rec.flush()
    data = path.read_bytes()
    rec.disconnect()
    return data


@pytest.fixture(scope="module")
def read_only(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path | None]:
    """A folder no run may be written into: a read-only tmpfs for root (``mount``),
    a folder without write permission for others; None where neither can be made."""
    folder = tmp_path_factory.mktemp("read-only")
    if os.geteuid() != 0:
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)
        return
    cmd = ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)]
    if not shutil.which("mount") or subprocess.run(cmd, capture_output=True).returncode:
        yield None
        return
    yield folder
    subprocess.run(["umount", "-l", str(folder)], capture_output=True, check=False)


def _listing(folder: Path) -> list[str]:
    """Every path below ``folder``, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize(
    ("family", "argv", "culprit"), CASES, ids=[" ".join(a)[:60] for _, a, _ in CASES]
)
def test_bad_input_is_one_line_and_exit_2(
    family: str,
    argv: list[str],
    culprit: str,
    files: Path,
    read_only: Path | None,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    if any("{ro}" in a for a in argv) and read_only is None:
        pytest.skip("no read-only folder can be made here")
    runs = files / "runs"
    run_ids = sorted(p.name for p in runs.iterdir())
    logs = runs if argv[0] in READERS else tmp_path / "logs"
    values = {"tmp": files, "run0": run_ids[0], "run1": run_ids[1], "ro": read_only,
              "cut": files / "cut", "out": tmp_path / "out"}  # fmt: skip
    args = [a.format(**values) for a in argv]
    if argv[0] not in NO_LOGS and "--logs" not in args:
        args += ["--logs", str(logs)]
    before_inputs = _listing(files)
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, f"{family}: exit {code}, stderr {err!r}"
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), f"{family}: {err!r}"
    assert culprit in lines[0], f"{family}: {culprit!r} not named in {lines[0]!r}"
    assert "Traceback" not in err
    assert not (tmp_path / "logs").exists(), f"{family}: --logs was created"
    assert not (tmp_path / "out").exists(), f"{family}: --out was created"
    assert _listing(files) == before_inputs, f"{family}: an input folder changed"


def test_every_family_has_cases() -> None:
    families = {f for f, _, _ in CASES}
    assert {"binary config", "long name", "float edge", "output path", "memory"} <= families
    assert {"tune validation", "consistency"} <= families
    assert {"before side effects", "one range", "absurd", "faults"} <= families


def test_native_warn_lines_become_one_plain_line() -> None:
    from toolbox.commands.native_stderr import summarise

    caught = (
        "\x1b[2m2026-01-01T00:00:00.1Z\x1b[0m \x1b[33m WARN\x1b[0m \x1b[2mre_mcap::recover"
        "\x1b[0m\x1b[2m:\x1b[0m MCAP file appears truncated\n"
        "2026-01-01T00:00:00.2Z  WARN re_mcap::recover: Dropping 1 chunk\n"
        "warning: run.mcap: MCAP file is truncated\n"
    )
    assert summarise(caught) == ["warning: run.mcap: MCAP file is truncated"]
    native_only = caught.rsplit("warning:", 1)[0]
    assert summarise(native_only) == [
        "warning: Rerun reader: MCAP file appears truncated (and 1 more)"
    ]
    assert summarise("") == []


@pytest.fixture
def signals_restored() -> Iterator[None]:
    """SIGINT and SIGTERM handlers as they were (a stopped command leaves them ignored)."""
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    yield
    for sig, handler in saved.items():
        signal.signal(sig, handler)


def _terminated(*args: Any, **kwargs: Any) -> None:
    """Stands in for the work of a command: SIGTERM arrives while it runs."""
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)


@pytest.mark.usefixtures("signals_restored")
@pytest.mark.parametrize(
    ("argv", "work"),
    [
        (["tune", "--budget", "40", "--population", "10"], "toolbox.tuning.run.tune"),
        (["pareto", "--budget", "40", "--population", "10", "--points", "2"],
         "toolbox.tuning.pareto.pareto"),
        (["simulate", "--no-plot"], "toolbox.sim.record.record_trajectories"),
    ],
    ids=["tune", "pareto", "simulate"],
)  # fmt: skip
def test_sigterm_is_one_line_and_exit_143_for_every_command(
    argv: list[str],
    work: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.setattr(work, _terminated)
    start = time.monotonic()
    code = main([*argv, "--logs", str(tmp_path / "logs")])
    assert time.monotonic() - start < 25, "the signal did not stop the command"
    assert code == 143
    assert capsys.readouterr().err.splitlines() == ["error: interrupted by SIGTERM"]
    for run in (tmp_path / "logs").glob("*/summary.json"):  # a recorded run says so
        assert '"status": "interrupted"' in run.read_text()


def test_a_truncated_run_is_one_warning_line_per_query(tmp_path: Path) -> None:
    """The toolbox's warning, not the Rerun reader's log lines about the same file too
    (a subprocess: the reader writes to file descriptor 2 itself)."""
    rec = record_synthetic_run(tmp_path, ["setpoint1"], duration=10.0, chunk_size=8192)
    size = rec.mcap_path.stat().st_size
    with rec.mcap_path.open("r+b") as fh:
        fh.truncate(size // 2)
    argv = ["query", "--topic", "/controller/state", "--logs", str(tmp_path)]
    done = subprocess.run([sys.executable, "-m", "toolbox", *argv], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout
    warned = done.stderr.splitlines()
    assert len(warned) == 1 and "MCAP file is truncated" in warned[0], warned


@pytest.mark.parametrize(
    ("damage", "said"),
    [
        (lambda text: text[:60], "not JSON"),
        (lambda text: "[1, 2]", "not a JSON object"),
        (lambda text: text.replace('"complete"', '"running"'), "says status 'running'"),
        (lambda text: text.replace('"run_id": "', '"run_id": "x'), "run_id"),
    ],
    ids=["cut", "not an object", "stale status", "another run"],
)
def test_a_damaged_summary_json_marks_the_run_damaged(
    damage: Callable[[str], str], said: str, tmp_path: Path
) -> None:
    from toolbox.recording.query import runs_table

    rec = record_synthetic_run(tmp_path, ["setpoint1"], duration=1.0)
    summary = rec.run_dir / "summary.json"
    summary.write_text(damage(summary.read_text()))
    (row,) = runs_table(tmp_path).to_dict("records")
    assert row["status"] == "damaged" and said in row["error"], row["error"]


def test_a_write_that_fails_after_the_checks_is_one_line(read_only: Path | None) -> None:
    """The folder is read-only by the time the run is recorded (after every check):
    the recorder's one-line error, not the clean-up of the draft plot over it."""
    import toolbox
    from toolbox.errors import ToolboxError

    if read_only is None:
        pytest.skip("no read-only folder can be made here")
    res = toolbox.simulate(scenarios="setpoint1")
    with pytest.raises(ToolboxError) as info:
        res.record(read_only, plot=True)
    assert "\n" not in str(info.value) and "cannot create" in str(info.value)


@pytest.mark.slow
def test_an_unreachable_scheduler_leaves_no_campaign_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "campaign"
    argv = ["campaign", "--quick", "--scheduler", "tcp://127.0.0.1:9", "--out", str(out),
            "--logs", str(tmp_path / "logs")]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "cannot reach the Dask scheduler" in err[0]
    assert list(tmp_path.iterdir()) == []
