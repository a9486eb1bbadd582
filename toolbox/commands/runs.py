"""``sosmc runs``: the recorded runs of a logs folder, one line each."""

from __future__ import annotations

import argparse

HELP = "list the recorded runs (id, kind, status, labels, seed, start time, metrics)"

#: Columns of the text listing (metrics and other labels follow).
_SHOWN = ("run_id", "kind", "status", "controller", "optimizer", "seed", "start_time")
_HIDDEN = (
    "complete",
    "end_time",
    "scenarios",
    "config_hash",
    "code_revision",
    "path",
    "error",
    "duration_s",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc runs``."""
    from toolbox.commands.options import add_logs_argument

    add_logs_argument(parser)
    parser.add_argument(
        "--json", action="store_true", help="print the full runs table as a JSON list"
    )


def run(args: argparse.Namespace) -> int:
    """List the runs under ``args.logs``."""
    from toolbox.commands.checks import check_run_refs
    from toolbox.commands.native_stderr import plain_native_warnings
    from toolbox.recording.cli_output import frame_records, print_json, warnings_to_stderr
    from toolbox.recording.query import runs_table

    check_run_refs(args.logs, [])
    with plain_native_warnings(), warnings_to_stderr():
        table = runs_table(args.logs)
    if args.json:
        print_json(frame_records(table), indent=1)
        return 0
    if table.empty:
        print(f"no runs in {args.logs}")
        return 0
    # A column with missing seeds is float in pandas; seeds are integers.
    table["seed"] = table["seed"].astype("Int64")
    extra = [c for c in table.columns if c not in _SHOWN and c not in _HIDDEN]
    shown = table[[*_SHOWN, *extra]].astype(object).where(table[[*_SHOWN, *extra]].notna(), "-")
    print(shown.to_string(index=False))
    return 0
