"""Bad input from the command line: one line on stderr, exit 2, no traceback, nothing written.

One parametrised case per family of bad input (and the ones that always passed):
unreadable configs, names too long for the file system, numbers at the edges of
the float range, output paths that cannot be written, requests that would
exhaust memory, tuning inputs that fail validation, and the checks every
command shares. Every case must fail before any work starts: the ``--logs``
folder is never created and a folder of recorded runs is left as it was.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from toolbox.cli import main
from toolbox.recording.synthetic import record_synthetic_run

LONG = "x" * 300

#: (family, argv); ``{tmp}`` is a folder of prepared files, ``{logs}`` a folder
#: that must not appear, ``{runs}`` a folder of two recorded runs.
CASES: list[tuple[str, list[str]]] = [
    # a config that is not UTF-8 text, a folder, or missing
    ("binary config", ["simulate", "--config", "{tmp}/binary.toml"]),
    ("binary config", ["conditions", "--config", "{tmp}/binary.toml"]),
    ("binary config", ["tune", "--config", "{tmp}/binary.toml"]),
    ("binary config", ["nomoto", "--config", "{tmp}/binary.toml"]),
    ("binary config", ["campaign", "--quick", "--config", "{tmp}/binary.toml"]),
    ("binary config", ["simulate", "--coefficients", "{tmp}/binary.toml"]),
    ("binary config", ["conditions", "--envelope", "{tmp}/binary.toml"]),
    ("config folder", ["simulate", "--config", "{tmp}/folder"]),
    ("missing config", ["simulate", "--config", "{tmp}/missing.toml"]),
    ("invalid toml", ["simulate", "--config", "{tmp}/invalid.toml"]),
    # names and paths too long for the file system
    ("long name", ["simulate", "--config", f"{{tmp}}/{LONG}.toml"]),
    ("long name", ["simulate", "--coefficients", f"{{tmp}}/{LONG}.toml"]),
    ("long name", ["simulate", "--coefficients", LONG]),
    ("long name", ["conditions", "--envelope", f"{{tmp}}/{LONG}.toml"]),
    ("long name", ["simulate", "--logs", f"{{tmp}}/{LONG}"]),
    ("long name", ["tune", "--logs", f"{{tmp}}/{LONG}"]),
    ("long name", ["query", "--topic", "/controller/state", "--csv", f"{{tmp}}/{LONG}.csv"]),
    ("long name", ["campaign", "--quick", "--out", f"{{tmp}}/{LONG}"]),
    ("long name", ["replay", LONG]),
    ("long name", ["query", "--topic", "/controller/state", "--run", LONG]),
    ("long name", ["compare-runs", LONG, "{run1}"]),
    ("long name", ["runs", "--logs", LONG]),
    ("long path", ["simulate", "--logs", "{tmp}/" + "/".join(["y" * 200] * 30)]),
    # numbers at the edges of the float range that pass the option's range check
    ("float edge", ["simulate", "--speed", "1e-300"]),
    ("float edge", ["simulate", "--config", "{tmp}/slow_rate.toml"]),
    ("float edge", ["bench", "--repeats", "1000000000"]),
    ("float edge", ["nomoto", "--speed", "1e-300"]),
    ("float edge", ["simulate", "--speed", "1e300"]),
    ("float edge", ["simulate", "--gains", "1e-300,0.5,1.5,1"]),
    ("float edge", ["simulate", "--gains", "1e300,1e300,1e300,1e300"]),
    ("float edge", ["simulate", "--controller", "pid", "--gains", "1e300,0,0"]),
    ("float edge", ["conditions", "--gains", "1e-300,1e-300,1e-300,1e-300"]),
    ("float edge", ["conditions", "--gains", "1e300,1e300,1e300,1e300"]),
    ("float edge", ["conditions", "--gains", "inf,1,1,1"]),
    ("float edge", ["simulate", "--gains", "nan,1,1,1"]),
    ("float edge", ["query", "--topic", "/controller/state", "--end", "1e300"]),
    ("float edge", ["query", "--topic", "/controller/state", "--start=-1e300"]),
    ("float edge", ["query", "--topic", "/controller/state", "--start", "0", "--end", "inf"]),
    # output paths that are folders, files or in missing folders, checked up front
    ("output path", ["query", "--topic", "/controller/state", "--csv", "{tmp}/folder"]),
    ("output path", ["query", "--topic", "/controller/state", "--csv", "{tmp}/file/x.csv"]),
    ("output path", ["query", "--topic", "/controller/state", "--csv", "{tmp}/missing/x.csv"]),
    ("output path", ["campaign", "--quick", "--out", "{tmp}/file"]),
    ("output path", ["campaign", "--quick", "--out", "{tmp}/file/sub"]),
    ("output path", ["campaign", "--quick", "--report", "{tmp}/folder"]),
    ("output path", ["campaign", "--quick", "--report", "{tmp}/file/report.md"]),
    ("output path", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/folder"]),
    ("output path", ["compare-runs", "{run0}", "{run1}", "--out", "{tmp}/missing/c.rrd"]),
    ("output path", ["simulate", "--logs", "{tmp}/file"]),
    ("output path", ["tune", "--logs", "{tmp}/file/logs"]),
    # requests that would exhaust memory, refused with the estimate
    ("memory", ["simulate", "--config", "{tmp}/tiny_dt.toml"]),
    ("memory", ["tune", "--config", "{tmp}/tiny_dt.toml"]),
    ("memory", ["conditions", "--config", "{tmp}/tiny_dt.toml"]),
    ("memory", ["bench", "--candidates", str(10**12)]),
    ("memory", ["campaign", "--seeds", str(10**12)]),
    ("memory", ["campaign", "--workers", str(10**6)]),
    ("memory", ["campaign", "--draws", str(10**12)]),
    ("memory", ["bench", "--steps", str(10**12)]),
    ("memory", ["bench", "--logging", "--samples", str(10**13)]),
    # tuning inputs that fail validation leave no run folder
    ("tune validation", ["tune", "--optimizer", "nope"]),
    ("tune validation", ["tune", "--backend", "nope"]),
    ("tune validation", ["tune", "--budget", "0"]),
    ("tune validation", ["tune", "--population", "0"]),
    ("tune validation", ["tune", "--population", "1"]),
    ("tune validation", ["tune", "--space", "nope"]),
    ("tune validation", ["tune", "--controller", "pid", "--space", "paper"]),
    ("tune validation", ["tune", "--config", "{tmp}/bad_gain.toml"]),
    # one rule for every command
    ("consistency", ["conditions", "--config", "{tmp}/inf_gain.toml"]),
    ("consistency", ["nomoto", "--config", "{tmp}/bad_gain.toml"]),
    ("consistency", ["simulate", "--config", "{tmp}/bad_gain.toml"]),
    ("consistency", ["query", "--topic", "/controller/state", "--scenario", "nope"]),
    ("consistency", ["compare-runs", "{run0}", "{run1}", "--scenario", "nope"]),
    ("consistency", ["simulate", "--coefficients", "{tmp}/missing.toml"]),
    # always refused cleanly
    ("known", ["simulate", "--controller", "nope"]),
    ("known", ["simulate", "--scenario", "nope"]),
    ("known", ["simulate", "--seed", "-1"]),
    ("known", ["simulate", "--gains", "1,2"]),
    ("known", ["simulate", "--coefficients", "nope"]),
    ("known", ["query", "--topic", "/no/such"]),
]

#: Commands that read runs: ``--logs`` is the recorded runs, left untouched.
READERS = ("query", "compare-runs", "replay", "runs")
#: Commands without ``--logs``.
NO_LOGS = ("nomoto", "conditions", "bench")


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
    runs = root / "runs"
    for seed in (1, 2):
        record_synthetic_run(runs, ["setpoint1"], duration=1.0, seed=seed)
    return root


def _listing(folder: Path) -> list[str]:
    """Every path below ``folder``, sorted."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize(("family", "argv"), CASES, ids=[" ".join(a)[:60] for _, a in CASES])
def test_bad_input_is_one_line_and_exit_2(
    family: str,
    argv: list[str],
    files: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    runs = files / "runs"
    run_ids = sorted(p.name for p in runs.iterdir())
    logs = runs if argv[0] in READERS else tmp_path / "logs"
    values = {"tmp": files, "run0": run_ids[0], "run1": run_ids[1]}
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
    assert "Traceback" not in err
    assert not (tmp_path / "logs").exists(), f"{family}: --logs was created"
    assert _listing(files) == before_inputs, f"{family}: an input folder changed"


def test_every_family_has_cases() -> None:
    families = {f for f, _ in CASES}
    assert {"binary config", "long name", "float edge", "output path", "memory"} <= families
    assert {"tune validation", "consistency"} <= families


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
