"""``sosmc replay``: open a recorded run in the Rerun viewer."""

from __future__ import annotations

import argparse

HELP = "open a recorded run in the Rerun viewer (or print the command that opens it)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc replay``."""
    from toolbox.commands.options import add_logs_argument

    parser.add_argument(
        "run", metavar="RUN", help="run id, unique id prefix, 'latest' or run folder"
    )
    add_logs_argument(parser)
    parser.add_argument(
        "--web",
        action="store_true",
        help="serve the web viewer instead (no display needed; Ctrl+C stops)",
    )
    parser.add_argument(
        "--print",
        dest="print_only",
        action="store_true",
        help="only print the recording's path and the viewer command",
    )


def run(args: argparse.Namespace) -> int:
    """Open ``<run>/run.rrd`` (a damaged or truncated file is a one-line error)."""
    from toolbox.commands.checks import check_run_refs
    from toolbox.recording.integrity import require_intact_rrd
    from toolbox.recording.run_folder import RRD_NAME, resolve_run
    from toolbox.recording.viewer import open_recording, viewer_command

    check_run_refs(args.logs, [args.run])
    rrd = resolve_run(args.logs, args.run) / RRD_NAME
    require_intact_rrd(rrd)
    if args.print_only:
        print(" ".join(viewer_command(rrd, web=args.web)))
        return 0
    print(open_recording(rrd, web=args.web))
    return 0
