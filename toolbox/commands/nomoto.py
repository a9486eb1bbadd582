"""``sosmc nomoto``: the linearised Nomoto model of the plant (SPEC 1.2)."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "linearise the plant straight ahead and print its Nomoto model"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc nomoto``."""
    from toolbox.commands.options import (
        add_config_argument,
        add_plant_arguments,
        add_vehicle_argument,
    )

    add_config_argument(parser)
    add_vehicle_argument(parser)
    add_plant_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _poles(poles: tuple[complex, ...]) -> list[Any]:
    """Real poles as numbers, complex ones as [re, im] pairs (rad/s)."""
    return [p.real if abs(p.imag) < 1e-12 else [p.real, p.imag] for p in poles]


def nomoto_report(args: argparse.Namespace) -> dict[str, Any]:
    """The numbers ``sosmc nomoto`` prints, as a dict."""
    from dataclasses import asdict

    from toolbox.commands.common import config_from_args
    from toolbox.plant.model import SwayYawModel
    from toolbox.plant.nomoto import linearise

    cfg = config_from_args(args)
    model = SwayYawModel.from_settings(cfg.plant)
    lin = linearise(model)
    n, ns = lin.nomoto, lin.nomoto_servo
    form = asdict(lin.paper_form)
    return {
        "coefficients": model.coefficients.name,
        "speed": model.speed,
        **{k: form[k] for k in ("C1", "C2", "C3")},
        "sideslip_row": {k: form[k] for k in ("a_bb", "a_br", "b_b")},
        "K": n.K,
        "T1": n.T1,
        "T2": n.T2,
        "T3": n.T3,
        "T": n.T,
        "poles": _poles(n.poles),
        "open_loop_stable": all(p.real < 0 for p in n.poles),
        "A": lin.hull.A[:2, :2],
        "B": lin.hull.B[:2, 0],
        "with_servo": {
            "T_delta": lin.rudder_time_constant,
            "K": ns.K,
            "T1": ns.T1,
            "T2": ns.T2,
            "T3": ns.T3,
            "T": ns.T,
            "poles": _poles(ns.poles),
        },
    }


def run(args: argparse.Namespace) -> int:
    """Print the Nomoto report as text or JSON."""
    from toolbox.commands.common import format_table, print_json

    rep = nomoto_report(args)
    if args.json:
        print_json(rep)
        return 0
    ws = rep["with_servo"]
    print(f"Plant '{rep['coefficients']}' straight ahead at U = {rep['speed']} m/s")
    print(
        f"paper form  r_dot = C1 r + C2 beta + C3 delta:  C1 = {rep['C1']:.5g} 1/s, "
        f"C2 = {rep['C2']:.5g} 1/s^2, C3 = {rep['C3']:.5g} 1/s^2"
    )
    print("r/delta = K (1 + T3 s) / ((1 + T1 s)(1 + T2 s));  first order K / (1 + T s)\n")
    rows = [
        [
            name,
            d["K"],
            d["T1"],
            d["T2"],
            d["T3"],
            d["T"],
            ", ".join(
                f"{p:.4g}" if isinstance(p, float) else f"{p[0]:.4g}{p[1]:+.4g}j"
                for p in d["poles"]
            ),
        ]
        for name, d in (("bare hull", rep), (f"with servo (T_delta {ws['T_delta']} s)", ws))
    ]
    print(format_table(["model", "K 1/s", "T1 s", "T2 s", "T3 s", "T s", "poles rad/s"], rows))
    if not rep["open_loop_stable"]:
        print("\nopen-loop UNSTABLE: a negative T2 is the Nomoto signature of the unstable pole")
    return 0
