"""``sosmc query``: one topic of recorded runs as a table, CSV or JSON."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "print or export one recorded topic (filters: runs, scenarios, time window)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc query``."""
    from toolbox.commands.options import add_logs_argument

    parser.add_argument("--topic", required=True, help="topic, e.g. /controller/state")
    parser.add_argument(
        "--run",
        action="append",
        default=None,
        metavar="ID",
        help="run id, unique id prefix, 'latest' or run folder (repeatable; "
        "default: every run in --logs)",
    )
    parser.add_argument(
        "--scenario",
        action="append",
        default=None,
        metavar="NAME",
        help="keep only this scenario (repeatable)",
    )
    parser.add_argument(
        "--start", type=float, default=None, metavar="S", help="keep samples with t >= S seconds"
    )
    parser.add_argument(
        "--end", type=float, default=None, metavar="S", help="keep samples with t < S seconds"
    )
    add_logs_argument(parser)
    output = parser.add_mutually_exclusive_group()
    output.add_argument(
        "--csv",
        type=Path,
        default=None,
        metavar="FILE",
        help="write all rows to FILE (17 significant digits)",
    )
    output.add_argument(
        "--json", action="store_true", help="print all rows as a JSON list (timestamps in ns)"
    )


def run(args: argparse.Namespace) -> int:
    """Load ``args.topic`` from the selected runs and print or write it."""
    from toolbox.commands.checks import check_output_file, check_run_refs
    from toolbox.commands.native_stderr import plain_native_warnings
    from toolbox.errors import ToolboxError
    from toolbox.recording.cli_output import frame_records, print_json, warnings_to_stderr
    from toolbox.recording.mcap_read import require_topic
    from toolbox.recording.query import check_scenarios, find_mcap_files, load_topic, time_window
    from toolbox.recording.run_folder import resolve_run
    from toolbox.recording.topics import check_topic

    check_topic(args.topic)
    time_window(args.start, args.end)
    check_run_refs(args.logs, args.run or [])
    if args.csv is not None:
        check_output_file(args.csv, "--csv")
    with plain_native_warnings(), warnings_to_stderr():
        if args.run:
            sources = [resolve_run(args.logs, ref) for ref in args.run]
            check_scenarios(sources, args.scenario)
            frame = load_topic(
                sources,
                args.topic,
                scenarios=args.scenario,
                start=args.start,
                end=args.end,
                errors="raise",
            )
        else:
            sources = [args.logs]
            check_scenarios(sources, args.scenario)
            frame = load_topic(
                args.logs, args.topic, scenarios=args.scenario, start=args.start, end=args.end
            )
        if frame.empty:
            require_topic(find_mcap_files(sources), args.topic)
    if args.json:
        print_json(frame_records(frame))
    elif args.csv is not None:
        try:
            frame.to_csv(args.csv, index=False, float_format="%.17g")
        except OSError as exc:
            raise ToolboxError(f"cannot write --csv {args.csv}: {exc.strerror}") from None
        print(f"wrote {len(frame)} rows of {args.topic} to {args.csv}")
    else:
        print(frame.to_string(index=False, max_rows=20))
        print(f"{len(frame)} rows of {args.topic} from {frame['run_id'].nunique()} run(s)")
    return 0
