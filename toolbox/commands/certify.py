"""``sosmc certify``: a design on fresh plants of the ``[uncertainty]`` box.

The work is :func:`toolbox.certificate.run.certify`; this command checks the
inputs, records the run (``/certificate/plants``) and formats
:meth:`~toolbox.certificate.result.CertificateResult.to_dict`.
"""

from __future__ import annotations

import argparse
from typing import Any

HELP = "certify a design: violation probability bound on fresh plants of the box"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``sosmc certify``."""
    from toolbox.commands.options import (
        CONTROLLER_NAMES,
        add_config_argument,
        add_discretisation_argument,
        add_from_run_argument,
        add_logs_argument,
        add_profile_argument,
        add_vehicle_argument,
    )

    add_profile_argument(parser)
    add_config_argument(parser)
    add_from_run_argument(parser)
    add_vehicle_argument(parser)
    parser.add_argument(
        "--gains",
        required=True,
        help="comma-separated gains: sosmc lam,mu1,mu2,wt; fosmc lam,k,phi; pid kp,ki,kd",
    )
    parser.add_argument(
        "--controller",
        default=None,
        choices=CONTROLLER_NAMES,
        help="law of the gains (default: the config's [controller] kind, sosmc)",
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="certificate seed (default: [certificate] seed)"
    )
    parser.add_argument(
        "--plants",
        type=int,
        default=None,
        help="fresh plants N (default: [certificate] plants; 0 = the binomial minimum)",
    )
    parser.add_argument("--backend", default="auto", help="auto, compiled or numpy")
    add_discretisation_argument(parser)
    add_logs_argument(parser, "folder for run output")
    parser.add_argument(
        "--record",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="record a run folder with /certificate/plants (default: yes)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def certify_report(args: argparse.Namespace) -> dict[str, Any]:
    """Check the inputs, certify, record; the report dict."""
    from dataclasses import replace

    from toolbox.certificate.record import record_certificate
    from toolbox.certificate.run import certify, resolve_settings
    from toolbox.commands.common import check_logs, config_from_args, config_path, parse_gains
    from toolbox.config_io import to_dict
    from toolbox.errors import ConfigError
    from toolbox.recording.recorder import RunRecorder

    if args.record:
        check_logs(args.logs)
    cfg = config_from_args(args)
    gains = parse_gains(args.gains, cfg.controller.kind)
    for option, value in (("--seed", args.seed), ("--plants", args.plants)):
        try:
            resolve_settings(cfg.certificate, **{option[2:]: value})
        except ConfigError as exc:
            raise ConfigError(f"{option} {value}: {exc}") from None
    cfg = replace(cfg, certificate=resolve_settings(cfg.certificate, args.seed, args.plants))
    cert = certify(cfg, gains, backend=args.backend)
    report = cert.to_dict()
    if args.record:
        labels = {"controller": cert.controller}
        with RunRecorder.create(
            args.logs, "certificate", to_dict(cfg), config_path=config_path(args),
            seed=cfg.certificate.seed, labels=labels,
        ) as rec:  # fmt: skip
            record_certificate(rec, cert)
        report.update(run_dir=str(rec.run_dir), mcap=str(rec.mcap_path), rrd=str(rec.rrd_path))
    return report


def certificate_line(cert: dict[str, Any]) -> str:
    """One line: the certificate's count, bound and verdict on the box."""
    verdict = "certified" if cert["certified"] else "NOT certified"
    sign = "<=" if cert["certified"] else ">"
    return (
        f"certificate ({cert['plants']} fresh plants of the box, seed {cert['seed']}): "
        f"{cert['violations']} break a requirement, violation probability <= "
        f"{cert['violation_rate_upper']:.3g} at {cert['confidence']:g} confidence: "
        f"{verdict} ({sign} epsilon {cert['epsilon']:g})"
    )


def _table(rep: dict[str, Any]) -> str:
    """Per requirement: limit, cases, violations, bound, worst value and its plant."""
    from toolbox.commands.common import format_table

    rows = []
    for r in rep["requirements"]:
        where = r["where"]
        at = "-" if where is None else f"{where['scenario']}, plant {where['plant']}"
        rows.append(
            [
                r["name"], r["limit"], r["cases"], r["case_violations"], r["violations"],
                r["violation_rate_upper"], r["worst"], at,
            ]
        )  # fmt: skip
    head = ["requirement", "limit", "cases", "broken", "plants", "bound", "worst", "worst at"]
    return format_table(head, rows)


def run(args: argparse.Namespace) -> int:
    """Certify and print the result as text or JSON."""
    from toolbox.commands.common import print_json

    rep = certify_report(args)
    if args.json:
        print_json(rep)
        return 0
    gains = ", ".join(f"{k} = {v:.4g}" for k, v in rep["gains"].items())
    print(
        f"{rep['controller']} ({gains}) on {rep['plants']} fresh plants of the [uncertainty] "
        f"box, each on its own sensor noise: {rep['cases']} cases in {rep['elapsed_s']:.1f} s "
        f"({rep['backend']} simulator)\n"
    )
    print(_table(rep) + "\n")
    print(certificate_line(rep))
    nominal = "every requirement met" if rep["nominal"]["deployable"] else "requirements NOT met"
    print(f"nominal plant (noise seed {rep['nominal']['noise_seed']}): {nominal}")
    if rep["deployable"]:
        print("deployable: nominal plant and certificate")
    else:
        print("NOT deployable:")
        print("\n".join(f"  - {reason}" for reason in rep["reasons"]))
    if "run_dir" in rep:
        print(f"\nrun recorded in {rep['run_dir']}")
    return 0
