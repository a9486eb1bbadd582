"""``sosmc compare-runs``: one Rerun recording overlaying several runs."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "overlay several runs in one Rerun recording (shared plots per scenario)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc compare-runs``."""
    from toolbox.commands.options import add_logs_argument

    parser.add_argument(
        "runs",
        nargs="+",
        metavar="RUN",
        help="two or more run ids, unique id prefixes or run folders",
    )
    add_logs_argument(parser)
    parser.add_argument(
        "--scenario",
        action="append",
        default=None,
        metavar="NAME",
        help="include only this scenario (repeatable)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="FILE",
        help="recording to write (default: <logs>/compare-<time>-<hash>.rrd)",
    )
    parser.add_argument(
        "--open", action="store_true", help="open the recording in the Rerun viewer afterwards"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    """Write the comparison recording and say where it is."""
    from toolbox.commands.checks import check_output_file, check_run_refs
    from toolbox.commands.native_stderr import plain_native_warnings
    from toolbox.recording.cli_output import print_json, warnings_to_stderr
    from toolbox.recording.compare import default_output, write_comparison
    from toolbox.recording.query import check_scenarios
    from toolbox.recording.run_folder import resolve_run
    from toolbox.recording.viewer import open_recording, viewer_command

    if args.out is not None:
        check_output_file(args.out, "--out", new=True)
    check_run_refs(args.logs, args.runs)
    run_dirs = [resolve_run(args.logs, ref) for ref in args.runs]
    check_scenarios(run_dirs, args.scenario)
    out = args.out or default_output(args.logs, [d.name for d in run_dirs])
    with plain_native_warnings(), warnings_to_stderr():
        result = write_comparison(run_dirs, out, args.scenario)
    if args.json:
        print_json(
            {
                "rrd": str(result.path),
                "recording_id": result.recording_id,
                "runs": list(result.run_ids),
                "scenarios": list(result.scenarios),
            },
            indent=1,
        )
    else:
        print(
            f"wrote {result.path} ({len(result.run_ids)} runs, "
            f"scenarios: {', '.join(result.scenarios) or 'none'})"
        )
        print(f"open it with: {' '.join(viewer_command(result.path))}")
    if args.open:
        print(open_recording(result.path))
    return 0
