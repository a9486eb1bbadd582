"""``sosmc conditions``: Phi, Gamma_m/M and the eq. 15 stability conditions (SPEC 2.1)."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "check the super-twisting stability conditions (eq. 15) and synthesise minimal gains"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc conditions``."""
    from toolbox.commands.options import add_config_argument, add_vehicle_argument

    add_config_argument(parser)
    add_vehicle_argument(parser)
    parser.add_argument(
        "--gains",
        metavar="LAM,MU1,MU2,WT",
        default=None,
        help="super-twisting gains (default: the config's [controller.sosmc])",
    )
    parser.add_argument(
        "--envelope",
        metavar="FILE",
        default=None,
        help="envelope TOML file (default: built-in = experiments/configs/envelope.toml)",
    )
    parser.add_argument(
        "--uncertain",
        action="store_true",
        help="also certify every plant of the config's [uncertainty] box (JSON: a 'box' block)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def conditions_report(args: argparse.Namespace) -> dict[str, Any]:
    """The numbers ``sosmc conditions`` prints, as a dict."""
    from toolbox.commands.common import config_from_args, parse_gains
    from toolbox.symbolic.report import check_conditions

    gains = None if args.gains is None else parse_gains(args.gains, "sosmc")
    cfg = config_from_args(args)
    return check_conditions(cfg, gains, args.envelope, box=args.uncertain).to_dict()


def _condition_rows(lv: dict[str, Any], mo: dict[str, Any]) -> list[list[Any]]:
    """The table rows of both conditions."""
    return [
        ["Levant (eq. 15)", "yes" if lv["holds"] else "NO", lv["mu1_margin"], lv["mu2sq_margin"]],
        ["Moreno-Osorio LMI", "yes" if mo["holds"] else "NO", mo["Phi_margin"], float("nan")],
    ]


def _print_box(box: dict[str, Any]) -> None:
    """The certificate over every plant of the uncertainty box."""
    from toolbox.commands.common import format_table

    r, syn = box["ranges"], box["synthesis"]
    n_coef = len(r) - list(r).index("U") - 1  # the coefficients follow the speed
    state = "certified" if box["certified"] else "NOT certified (gap above tolerance)"
    print(
        "\nCertificate for EVERY plant of the [uncertainty] box: speed U in "
        f"[{r['U'][0]:.3g}, {r['U'][1]:.3g}] m/s, rudder effectiveness in "
        f"[{r['kappa'][0]:.3g}, {r['kappa'][1]:.3g}], {n_coef} hydrodynamic coefficients "
        f"in their ranges, disturbance in [{r['d'][0]:.3g}, {r['d'][1]:.3g}] rad/s^2 "
        f"(controller: {box['nominal_model']})"
    )
    print(
        f"Phi <= {box['Phi_upper']:.5g} rad/s^3 over the box ({state}; best point "
        f"{box['Phi_lower']:.5g}; {box['seconds']:.1f} s, {box['boxes']} boxes)"
    )
    print(f"Gamma_m = {box['Gamma_m']:.5g}, Gamma_M = {box['Gamma_M']:.5g} 1/s^2 over the box\n")
    rows = _condition_rows(box["levant"], box["moreno_osorio"])
    print(format_table(["condition (box)", "holds", "margin 1", "margin 2"], rows))
    print(
        f"gains certified for the whole box (safety factor {syn['safety_factor']:.3g}): "
        f"mu1 = {syn['mu1']:.4g}, mu2 = {syn['mu2']:.4g}"
    )


def _print_text(rep: dict[str, Any]) -> None:
    """Human-readable form of the report."""
    from toolbox.commands.common import format_table

    g, lv, mo, syn = rep["gains"], rep["levant"], rep["moreno_osorio"], rep["synthesis"]
    print("gains " + ", ".join(f"{k} = {v:.4g}" for k, v in g.items()))
    state = "certified" if rep["certified"] else "NOT certified (gap above tolerance)"
    print(
        f"Phi = sup |a_dot| <= {rep['Phi_upper']:.5g} rad/s^3, the certified upper bound the "
        f"margins use ({state}; best point {rep['Phi_lower']:.5g}; NLP "
        f"{rep['nlp_seconds']:.2f} s, interval branch and bound {rep['certify_seconds']:.2f} s, "
        f"{rep['certify_boxes']} boxes)"
    )
    print(f"Gamma_m = {rep['Gamma_m']:.5g}, Gamma_M = {rep['Gamma_M']:.5g} 1/s^2\n")
    print(format_table(["condition", "holds", "margin 1", "margin 2"], _condition_rows(lv, mo)))
    mu2_req = lv["mu2_required"]
    mu2_text = f"mu2 >= {mu2_req:.4g}" if mu2_req < float("inf") else "no mu2 (mu1 too small)"
    print(f"\nLevant needs mu1 > {lv['mu1_required']:.4g} and {mu2_text}")
    print(f"Moreno-Osorio tolerates Phi < {mo['Phi_max']:.4g} rad/s^3")
    print(
        f"minimal gains (safety factor {syn['safety_factor']:.3g}): "
        f"mu1 = {syn['mu1']:.4g}, mu2 = {syn['mu2']:.4g}"
    )
    print("(both conditions are sufficient only: failing designs may still converge)")
    print(
        f"(the conditions are continuous-time; the controller runs the {rep['discretisation']} "
        "discretisation)"
    )
    if "box" in rep:
        _print_box(rep["box"])


def run(args: argparse.Namespace) -> int:
    """Print the conditions report as text or JSON."""
    from toolbox.commands.common import print_json

    rep = conditions_report(args)
    if args.json:
        print_json(rep)
    else:
        _print_text(rep)
    return 0
