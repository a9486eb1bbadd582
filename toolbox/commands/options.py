"""Command-line options shared by the sub-commands.

Light on purpose: it imports only :mod:`argparse` and :mod:`pathlib`, so that
building the parser (``sosmc --help``) imports nothing heavy.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: Names of the control laws (the same as :data:`toolbox.control.settings.CONTROLLERS`).
CONTROLLER_NAMES = ("sosmc", "fosmc", "pid")
#: Names of the shipped profiles (the same as :data:`toolbox.profiles.PROFILES`).
PROFILE_NAMES = ("paper", "engineering")


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """``--config FILE`` (default: the built-in defaults = experiments/configs/default.toml)."""
    parser.add_argument(
        "--config",
        metavar="FILE",
        default=None,
        help="TOML config file (default: built-in defaults)",
    )


def add_profile_argument(parser: argparse.ArgumentParser) -> None:
    """``--profile paper|engineering|FILE``: start from a shipped profile (``--config`` on top)."""
    parser.add_argument(
        "--profile",
        metavar="NAME",
        default=None,
        help=(
            f"start from a profile: {', '.join(PROFILE_NAMES)} or a TOML file; a --config "
            "file is laid over it (default: the built-in defaults = paper)"
        ),
    )


def add_from_run_argument(parser: argparse.ArgumentParser) -> None:
    """``--from-run RUN``: the effective config recorded by a run (instead of ``--config``)."""
    parser.add_argument(
        "--from-run",
        metavar="RUN",
        default=None,
        help="use the config recorded by this run (id, prefix, 'latest' or folder in --logs)",
    )


def add_logs_argument(
    parser: argparse.ArgumentParser, what: str = "folder holding the run folders"
) -> None:
    """``--logs DIR`` (default ``logs``), shared by every command that writes or reads runs."""
    parser.add_argument(
        "--logs", type=Path, default=Path("logs"), metavar="DIR", help=f"{what} (default: logs)"
    )


def add_plant_arguments(parser: argparse.ArgumentParser) -> None:
    """``--speed U`` and ``--coefficients NAME|FILE`` overrides of ``[plant]``."""
    parser.add_argument("--speed", type=float, default=None, help="surge speed U, m/s")
    parser.add_argument(
        "--coefficients",
        default=None,
        help="coefficient set name (remus100, nomoto_stable) or TOML file",
    )


def add_discretisation_argument(parser: argparse.ArgumentParser) -> None:
    """``--discretisation explicit|implicit``: override ``[controller.sosmc] discretisation``."""
    parser.add_argument(
        "--discretisation",
        choices=("explicit", "implicit"),
        default=None,
        help="super-twisting discretisation (default: config, explicit)",
    )


def add_vehicle_argument(parser: argparse.ArgumentParser) -> None:
    """``--vehicle FILE``: the plant identified by ``sosmc identify`` (its coefficients,
    servo and speed range; :func:`toolbox.identification.vehicle.apply_vehicle`).

    :func:`toolbox.commands.common.config_from_args` applies it; a command that
    builds its config otherwise calls :func:`toolbox.commands.common.vehicle_from_args`.
    """
    parser.add_argument(
        "--vehicle",
        metavar="FILE",
        default=None,
        help="vehicle file from sosmc identify: its coefficients, servo and speed range",
    )
