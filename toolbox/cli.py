"""``sosmc`` command line: a thin dispatcher over :mod:`toolbox.commands`.

Each sub-command lives in its own module under ``toolbox/commands/`` and exposes
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``. Heavy
imports happen inside ``run`` so that ``sosmc --help`` stays fast.

User errors (:class:`~toolbox.errors.ToolboxError`, bad arguments) print one line
to stderr and exit with status 2 (3 for requirements no controller can meet on the
nominal plant, :class:`~toolbox.errors.InfeasibleError`); an interrupted run
(SIGINT, SIGTERM) exits with 128 + the signal number after its files are finished.
A traceback means a bug.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from typing import NoReturn

from toolbox import __version__
from toolbox.errors import InfeasibleError, ToolboxError
from toolbox.recording.interrupts import InterruptGuard

#: Sub-command name -> module under ``toolbox.commands``.
COMMANDS: dict[str, str] = {
    "nomoto": "nomoto",
    "simulate": "simulate",
    "conditions": "conditions",
    "tune": "tune",
    "certify": "certify",
    "pareto": "pareto",
    "bench": "bench",
    "runs": "runs",
    "query": "query",
    "replay": "replay",
    "compare-runs": "compare_runs",
    "compare-laws": "compare_laws",
    "campaign": "campaign",
    "profile": "profile",
    "export": "export",
    "identify": "identify",
    "compare-model": "compare_model",
    "manoeuvre": "manoeuvre",
    "validate": "validate",
}


#: Commands that record a run: the process that writes its Rerun file is forked
#: first, so that its import of rerun-sdk overlaps the command's own work.
RECORDING_COMMANDS: tuple[str, ...] = ("simulate", "tune", "pareto", "compare-laws", "campaign")


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line, not usage plus message."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {self.prog}: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The full ``sosmc`` parser with every registered sub-command."""
    parser = _Parser(prog="sosmc", description="AUV heading-control design toolbox.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(f"toolbox.commands.{module_name}")
        cmd = sub.add_parser(name, help=module.HELP.replace("%", "%%"), description=module.HELP)
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sosmc`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    if args.command in RECORDING_COMMANDS:
        from toolbox.recording.rerun_process import prestart

        prestart()
    guard = InterruptGuard()  # SIGTERM like Ctrl-C: one line, exit 143, clean-ups run
    guard.install()
    try:
        return int(args._run(args) or 0)
    except InfeasibleError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except ToolboxError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # The reader of stdout went away (e.g. `| head`): stop quietly, as Unix tools do.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt as exc:
        # 128 + signal number, the shell's convention (SIGINT 130, SIGTERM 143).
        signum = getattr(exc, "signum", 2)
        for sig in (signal.SIGINT, signal.SIGTERM):  # a second Ctrl-C must not cut the exit
            signal.signal(sig, signal.SIG_IGN)
        print(f"error: {str(exc) or 'interrupted by SIGINT'}", file=sys.stderr)
        return 128 + signum
    finally:
        if guard.received is None:  # after a signal, the handlers above stay (SIG_IGN)
            guard.restore()
