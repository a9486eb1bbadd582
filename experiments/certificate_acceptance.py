"""Measure the certificate's acceptance: tune seeds, certify each design on another stream.

For every optimizer seed S this runs, one after the other (never in parallel, so
the wall times compare), the two commands a user runs::

    sosmc tune --profile P [--config F] --seed S --json
    sosmc certify --profile P --gains <the tuned design> --seed C --json

and prints one Markdown table row per seed: the tuned J (in sample), the
certificate's violating plants of N and its Clopper-Pearson bound at the
profile's confidence, ``deployable`` of tune's certificate (the reserved stream,
``[certificate] seed``) and of the certificate on stream ``C``, and the wall time
of each command. ``--tune-config F`` tunes with another method (``F`` laid over the
profile, e.g. ``experiments/configs/engineering_before_certificate.toml``) and still
certifies with the profile as shipped, so two methods' designs meet the same
test. ``--out`` keeps every JSON object for later reading::

    python experiments/certificate_acceptance.py --profile engineering --seeds 0 1 2 3 4 \\
        --certify-seed 123456 --out cert.json
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

GAIN_ORDER = {
    "sosmc": ("lam", "mu1", "mu2", "wt"),
    "fosmc": ("lam", "k", "phi"),
    "pid": ("kp", "ki", "kd"),
}


def run_json(args: list[str]) -> tuple[dict[str, Any], float]:
    """Run ``sosmc ARGS --json``; its JSON object and the wall time, s."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "toolbox", *args, "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - start
    if done.returncode not in (0, 3):
        raise SystemExit(f"sosmc {' '.join(args)}: exit {done.returncode}\n{done.stderr}")
    return json.loads(done.stdout), wall


def gains_text(tuned: dict[str, Any]) -> str:
    """The design of ``tune --json`` as ``--gains`` takes it, at full precision."""
    order = GAIN_ORDER[tuned["controller"]]
    return ",".join(repr(float(tuned["best"][name])) for name in order)


def cpu_model() -> str:
    """``Model name`` of ``lscpu`` (the platform's processor string without it)."""
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return platform.processor() or "unknown"
    for line in out.splitlines():
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return "unknown"


def measure(
    profile: str, config: Path | None, seed: int, certify_seed: int, logs: Path
) -> dict[str, Any]:
    """Tune with ``seed`` (``config`` laid over the profile), then certify the design on
    stream ``certify_seed`` with the profile alone (its requirements as shipped)."""
    base = ["--profile", profile, "--logs", str(logs)]
    over = ["--config", str(config)] if config is not None else []
    tuned, tune_s = run_json(["tune", *base, *over, "--seed", str(seed)])
    gains = gains_text(tuned)
    other, certify_s = run_json(
        ["certify", *base, "--gains", gains, "--seed", str(certify_seed), "--no-record"]
    )
    return {
        "seed": seed,
        "gains": gains,
        "J": tuned["cost"],
        "tune": tuned,
        "certify": other,
        "tune_s": tune_s,
        "certify_s": certify_s,
    }


def keep(out: Path | None, rows: list[dict[str, Any]]) -> None:
    """Write the outcomes so far to ``out`` (nothing measured is lost to a later failure)."""
    if out is not None:
        out.write_text(json.dumps(rows, indent=1) + "\n")


def row(m: dict[str, Any]) -> str:
    """One Markdown table row of :func:`measure`'s outcome."""
    a, b = m["tune"]["certificate"], m["certify"]
    return (
        f"| {m['seed']} | `{m['gains_short']}` | {m['J']:.4f} | {a['violations']}/{a['plants']} "
        f"| {a['violation_rate_upper']:.4f} | {a['deployable']} | {b['violations']}/{b['plants']} "
        f"| {b['violation_rate_upper']:.4f} | {b['deployable']} | {m['tune_s']:.0f} "
        f"| {m['certify_s']:.0f} |"
    )


HEADER = (
    "| seed | design (lam, mu1, mu2, wt) | J | violating / plants | bound | deployable "
    "| certify --seed C: violating / plants | bound | deployable | tune s | certify s |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="engineering")
    parser.add_argument(
        "--tune-config",
        dest="config",
        type=Path,
        default=None,
        help="TOML laid over the profile for tune only (a method to compare)",
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--certify-seed", type=int, default=123456)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="sosmc-acceptance-") as tmp:
        for seed in args.seeds:
            m = measure(args.profile, args.config, seed, args.certify_seed, Path(tmp))
            m["gains_short"] = ",".join(f"{float(g):.4g}" for g in m["gains"].split(","))
            rows.append(m)
            keep(args.out, rows)
            print(row(m), file=sys.stderr, flush=True)
    a = [m["tune"]["certificate"] for m in rows]
    share = [c["violations"] / c["plants"] for c in a]
    over = f" (tune --config {args.config})" if args.config else ""
    print(f"CPU: {cpu_model()}; profile {args.profile}{over}; certify --seed {args.certify_seed}")
    print(HEADER)
    print("\n".join(row(m) for m in rows))
    print(
        f"\nviolating share {min(share):.1%}-{max(share):.1%}, bound "
        f"{min(c['violation_rate_upper'] for c in a):.3f}-"
        f"{max(c['violation_rate_upper'] for c in a):.3f}; deployable "
        f"{sum(c['deployable'] for c in a)}/{len(a)} (tune), "
        f"{sum(m['certify']['deployable'] for m in rows)}/{len(rows)} (certify)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
