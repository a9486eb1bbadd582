"""``sosmc export``: from a profile with gains or from a recorded run, to C that compiles.

The acceptance line (engineering profile, the README's gains, then ``gcc
-std=c99 -Wall -Wextra -Wpedantic -Werror -O2 -c``), exports of the runs ``tune``
and ``simulate`` record, reproducing ``HeadingController.from_run`` of the same
run, their provenance in the header, and bad requests refused before any file is
written.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from toolbox import __version__
from toolbox.cli import main
from toolbox.export.native import NativeController, compile_shared
from toolbox.recording.recorder import RunRecorder
from toolbox.sim.controller import HeadingController

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
GAINS = "0.328,0.439,1.962,0.221"


def cli(*argv: str) -> tuple[int, str, str]:
    """Run ``sosmc argv``; exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(argv))
    return code, out.getvalue(), err.getvalue()


def comment_text(path: Path) -> str:
    """A file's text with its comment's wrapped lines joined (one space between words)."""
    return " ".join(re.sub(r"\n \*\s+", " ", path.read_text()).split())


#: The engineering profile made small enough for a test: its ensemble, screening and
#: held-out scores cut down, the certificate at its smallest (90 plants); still the
#: profile's laws (scheduled PID with the model feed-forward) and a certifying tune.
SMALL_ENGINEERING = """[simulation]
scenarios = ["setpoint1"]
[robust]
members = 2
noise_seeds = 2
screen_members = 0
screen_restarts = 1
oos_noise_seeds = 0
oos_members = 0
[certificate]
plants = 90
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """A ``simulate``, a ``tune`` and an engineering ``tune`` (which certifies) run
    recorded in one logs folder."""
    logs = tmp_path_factory.mktemp("logs")
    one = logs.parent / "one_scenario.toml"
    one.write_text('[simulation]\nscenarios = ["setpoint1"]\n')
    code, out, err = cli(
        "simulate", "--profile", "engineering", "--config", str(one), "--gains", GAINS,
        "--no-plot", "--json", "--logs", str(logs),
    )  # fmt: skip
    assert code == 0, err
    simulated = json.loads(out)
    code, out, err = cli(
        "tune", "--controller", "pid", "--budget", "20", "--population", "10", "--seed", "1",
        "--json", "--logs", str(logs),
    )  # fmt: skip
    assert code == 0, err
    tuned = json.loads(out)
    small = logs.parent / "small_engineering.toml"
    small.write_text(SMALL_ENGINEERING)
    code, out, err = cli(
        "tune", "--profile", "engineering", "--config", str(small), "--controller", "pid",
        "--budget", "20", "--population", "10", "--seed", "1", "--json", "--logs", str(logs),
    )  # fmt: skip
    assert code == 0, err
    certified = json.loads(out)
    assert "certificate" in certified
    with RunRecorder.create(logs, "campaign", {"campaign": {}}, seed=0) as rec:
        campaign = rec.run_dir.name
    return {"logs": logs, "simulate": simulated, "tune": tuned, "tune-engineering": certified,
            "config": one, "campaign": campaign}  # fmt: skip


def test_the_acceptance_line_exports_and_compiles(tmp_path: Path) -> None:
    out = tmp_path / "d"
    code, text, err = cli("export", "--profile", "engineering", "--gains", GAINS, "--out", str(out))
    assert code == 0 and err == "", err
    assert sorted(p.name for p in out.iterdir()) == ["README.md", "hc.c", "hc.h"]
    cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-c"]
    proc = subprocess.run([*cmd, str(out / "hc.c"), "-o", str(tmp_path / "hc.o")],
                          capture_output=True, text=True, check=False)  # fmt: skip
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    header = comment_text(out / "hc.h")
    assert "lam = 0.328, mu1 = 0.439, mu2 = 1.962, wt = 0.221" in header
    assert "discretisation = 'implicit'" in header and f"toolbox {__version__}" in header
    assert "20 deg/s" in header and "command rate limit: none" in header
    assert "exported sosmc" in text and "profile engineering" in text


@pytest.mark.parametrize("kind", ["simulate", "tune", "tune-engineering"])
def test_an_export_from_a_run_is_the_runs_controller(
    runs: dict[str, object], kind: str, tmp_path: Path
) -> None:
    report = runs[kind]
    assert isinstance(report, dict)
    run_id = Path(str(report["run_dir"])).name
    logs = str(runs["logs"])
    code, out, err = cli("export", "--from-run", run_id, "--logs", logs, "--out",
                         str(tmp_path), "--prefix", "auv", "--json")  # fmt: skip
    assert code == 0, err
    summary = json.loads(out)
    ctrl = HeadingController.from_run(run_id, logs)
    assert summary["gains"] == ctrl.gains == report.get("best", report.get("gains"))
    assert summary["run_id"] == run_id and summary["config_digest"] == run_id.rsplit("-", 1)[1]
    header = comment_text(tmp_path / "auv.h")
    assert f"run {run_id}" in header and summary["config_digest"] in header
    if kind == "simulate":
        assert summary["verdict"] == "" and "Verdict" not in header
    else:  # what the run's certificate found, in the header
        cert = report["certificate"]
        assert summary["verdict"] in header and summary["verdict"].startswith(
            f"deployable: {'yes' if report['deployable'] else 'no'}; certificate: "
            f"{'certified' if cert['certified'] else 'not certified'}, "
            f"{cert['violations']} of {cert['plants']} fresh plants break a requirement"
        )
    if kind == "tune-engineering":  # the profile's law: the scheduled PID
        assert "schedule speed, feedforward model" in header
    lib = compile_shared([tmp_path / "auv.c"], tmp_path / "auv.so")
    c = NativeController(lib, "auv")
    rng = np.random.default_rng(3)
    for _ in range(1500):
        u = [*rng.normal(0, [0.5, 0.1, 0.02, 0.5, 0.05, 0.02]), rng.uniform(1.0, 2.0)]
        assert c.step(*u) == ctrl.step(*u[:6], speed=u[6])
        assert c.raw == ctrl.command.raw


def test_the_digest_of_a_profile_export_is_that_of_its_simulate_run(
    runs: dict[str, object], tmp_path: Path
) -> None:
    """``simulate`` of a design records the config digest its export states."""
    code, out, err = cli("export", "--profile", "engineering", "--config", str(runs["config"]),
                         "--gains", GAINS, "--out", str(tmp_path), "--json")  # fmt: skip
    report = runs["simulate"]
    assert isinstance(report, dict) and code == 0, err
    simulate_digest = Path(str(report["run_dir"])).name.rsplit("-", 1)[1]
    assert json.loads(out)["config_digest"] == simulate_digest


def test_a_command_rate_limit_is_an_option(tmp_path: Path) -> None:
    pid = ["--controller", "pid", "--gains", "4.078,0,9.999", "--command-rate-max", "30"]
    code, _, err = cli("export", "--profile", "engineering", *pid, "--out", str(tmp_path))
    assert code == 0, err
    header = comment_text(tmp_path / "hc.h")
    assert "command rate limit: 0.5235987755982988 rad/s (30 deg/s)" in header
    assert "kp = 4.078, ki = 0.0, kd = 9.999" in header


#: (culprit in the message, arguments after ``export``); ``{out}`` must never appear.
BAD: list[tuple[str, list[str]]] = [
    ("--prefix", ["--prefix", "Bad-Name"]),
    ("--prefix", ["--prefix", "int"]),
    ("--prefix", ["--prefix", "x" * 40]),
    ("--gains", ["--gains", "1,2,3"]),
    ("--gains", ["--gains", "a,b,c,d"]),
    ("lam", ["--gains", "1e300,1,1,1"]),
    ("--command-rate-max", ["--command-rate-max", "-1"]),
    ("--command-rate-max", ["--command-rate-max", "nan"]),
    ("--from-run fixes the design", ["--from-run", "latest", "--gains", GAINS]),
    ("--from-run fixes the design", ["--from-run", "latest", "--profile", "paper"]),
    ("run not found", ["--from-run", "nowhere"]),
    ("--profile", ["--profile", "nowhere"]),
    ("speed", ["--speed", "-1"]),
    ("a design comes from a tune or simulate run", ["--from-run", "{campaign}"]),
    ("--from-run fixes the design: drop --vehicle", ["--from-run", "latest", "--vehicle", "v"]),
    ("vehicle file not found: nowhere.toml", ["--vehicle", "nowhere.toml"]),
    ("--vehicle and --coefficients", ["--vehicle", "v.toml", "--coefficients", "remus100"]),
]


@pytest.mark.parametrize(("culprit", "args"), BAD, ids=[" ".join(a) for _, a in BAD])
def test_a_bad_export_request_is_one_line_and_writes_nothing(
    runs: dict[str, object], culprit: str, args: list[str], tmp_path: Path
) -> None:
    out = tmp_path / "out"
    args = [a.replace("{campaign}", str(runs["campaign"])) for a in args]
    code, text, err = cli("export", "--out", str(out), "--logs", str(runs["logs"]), *args)
    assert code == 2 and text == ""
    assert err.count("\n") == 1 and culprit in err, err
    assert not out.exists()


def test_an_output_folder_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    code, _, err = cli("export", "--out", str(tmp_path / "file"))
    assert code == 2 and "--out" in err and "not a folder" in err
    code, _, err = cli("export", "--out", str(tmp_path / "file" / "sub"))
    assert code == 2 and "--out" in err
