"""``sosmc manoeuvre``: a standard manoeuvre on the toolbox's plant, recorded as a trial."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "run a zig-zag, turning circle, pull-out or multisine on the plant, recorded as a trial"
KINDS = ("zigzag", "turn", "pullout", "multisine")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc manoeuvre``."""
    from toolbox.commands.options import (
        add_config_argument,
        add_logs_argument,
        add_plant_arguments,
        add_vehicle_argument,
    )

    parser.add_argument("kind", choices=KINDS, help="the manoeuvre")
    add_config_argument(parser)
    add_vehicle_argument(parser)
    add_plant_arguments(parser)
    opt: dict[str, Any] = {"type": float, "default": None}
    parser.add_argument(
        "--rudder",
        metavar="DEG",
        help="rudder (zig-zag, turn, pull-out) or multisine peak; a turn's, pull-out's or "
        "multisine's within the rudder limit (15 deg, or the plant's if smaller)",
        **opt,
    )
    parser.add_argument(
        "--heading-change", metavar="DEG", help="zig-zag switching heading change", **opt
    )
    parser.add_argument("--duration", metavar="S", help="length after the start, s", **opt)
    parser.add_argument("--hold", metavar="S", help="pull-out: time at the rudder, s", **opt)
    parser.add_argument("--seed", type=int, default=0, help="measurement-noise seed")
    parser.add_argument("--no-noise", action="store_true", help="log the true signals")
    add_logs_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


#: Per kind: rudder (deg), duration (s), as for the shared trials.
DEFAULTS: dict[str, tuple[float, float]] = {
    "zigzag": (20.0, 120.0),
    "turn": (15.0, 90.0),
    "pullout": (10.0, 100.0),
    "multisine": (5.0, 150.0),
}


def manoeuvre_from_args(args: argparse.Namespace) -> Any:
    """The :class:`~toolbox.trials.manoeuvres.Manoeuvre` of the command line."""
    from toolbox.errors import ConfigError
    from toolbox.trials.manoeuvres import Manoeuvre, ManoeuvreNoise

    for option, value, kind in (("--hold", args.hold, "pullout"),
                                ("--heading-change", args.heading_change, "zigzag")):  # fmt: skip
        if value is not None and args.kind != kind:
            raise ConfigError(f"{option} {value:g}: only a {kind} has it, not a {args.kind}")
    rudder, duration = DEFAULTS[args.kind]
    rudder = args.rudder if args.rudder is not None else rudder
    kwargs: dict[str, Any] = {
        "kind": args.kind,
        "rudder_deg": rudder,
        "duration_s": args.duration if args.duration is not None else duration,
        "heading_change_deg": (
            abs(rudder) if args.heading_change is None else args.heading_change
        ),  # 0 is refused, not the default
    }
    if args.hold is not None:
        kwargs["hold_s"] = args.hold
    if args.no_noise:
        kwargs["noise"] = ManoeuvreNoise(0.0, 0.0, 0.0, 0.0, 0.0)
    try:
        return Manoeuvre(**kwargs)
    except ConfigError as exc:  # name the option, not the field behind it
        raise ConfigError(_option_message(str(exc), args)) from None


#: Manoeuvre field -> the option that sets it.
OPTIONS = {"rudder_deg": "--rudder", "heading_change_deg": "--heading-change",
           "duration_s": "--duration", "hold_s": "--hold"}  # fmt: skip


def _option_message(text: str, args: argparse.Namespace) -> str:
    """``text`` of a :class:`Manoeuvre` check with its field named as the option
    (``--hold 40 (default)`` when the option was not given)."""
    for field_name, option in OPTIONS.items():
        text = text.replace(f"< {field_name} =", f"< {option}")
    head, sep, rest = text.partition(" = ")
    if not sep or head not in OPTIONS:
        return text
    given = getattr(args, OPTIONS[head][2:].replace("-", "_"), None) is not None
    return f"{OPTIONS[head]} {rest}" if given else f"{OPTIONS[head]} (default) {rest}"


def run(args: argparse.Namespace) -> int:
    """Check, simulate, add noise, record, print."""
    from toolbox.commands.common import check_logs, config_from_args, print_json
    from toolbox.config_io import require_seed, to_dict
    from toolbox.plant.model import SwayYawModel
    from toolbox.trials.manoeuvres import check_rudder, run_manoeuvre
    from toolbox.trials.record import noise_rng, record_manoeuvre

    require_seed("--seed", args.seed)
    m = manoeuvre_from_args(args)
    cfg = config_from_args(args)
    check_logs(args.logs)
    model = SwayYawModel.from_settings(cfg.plant)
    given = "" if args.rudder is not None else f" (the {m.kind}'s default)"
    check_rudder(m, model, f"--rudder {m.rudder_deg:g}{given}")
    result = run_manoeuvre(m, model, cfg.simulation.dt)
    measured = result.measured(noise_rng(args.seed, m.name))
    rec = record_manoeuvre(args.logs, result, measured, to_dict(cfg), args.seed, args.config)
    report = {
        "manoeuvre": m.kind,
        "scenario": m.name,
        "rudder_deg": m.rudder_deg,
        "duration_s": m.duration_s,
        "speed": model.speed,
        "coefficients": model.coefficients.name,
        "seed": args.seed,
        "samples": int(result.columns["t"].size),
        "run_dir": str(rec.run_dir),
        "mcap": str(rec.mcap_path),
        "rrd": str(rec.rrd_path),
    }
    if args.json:
        print_json(report)
    else:
        print(f"{m.name} on {model.coefficients.name} at {model.speed:g} m/s, seed {args.seed}: "
              f"{report['samples']} samples")  # fmt: skip
        print(f"run recorded in {rec.run_dir} (read it back: toolbox.trials.load_trial)")
    return 0
