"""How much rudder each plant of the robust ensembles needs to hold the disturbance.

For every member of the ``[robust]`` tuning ensemble and of the held-out one (the
engineering profile by default), the rudder that holds the heading exactly
(``psi = r = 0``) against ``d(t) = s (bias + amplitude sin(omega t))`` follows from
the linear sway-yaw model (:func:`toolbox.requirements.need.holding_rudder`, with
``r = r_dot = 0``; w = 0 for the bias, w = omega for the sine). Any controller that keeps the
heading error small must command at least this rudder: its bias, sine
amplitude, the peak-to-peak ``2 |D_sine|`` over the steady window (which covers
the sine's extremes), the rudder rate amplitude ``omega |D_sine|`` and its RMS.
A requirement below what the plant needs cannot be met by any gains.

Usage::

    python experiments/feasibility.py [--profile engineering] [--json OUT]
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from toolbox.config import Config
from toolbox.plant.model import SwayYawModel
from toolbox.profiles import load_profile
from toolbox.requirements.need import holding_rudder
from toolbox.tuning.ensemble import HELD_OUT_STREAM, TUNING_STREAM, draw_members


def member_needs(cfg: Config, model: SwayYawModel, scale: float) -> dict[str, float]:
    """Rudder needs (deg, deg/s) of one plant under ``scale`` times the disturbance."""
    dist, s = cfg.disturbance, scale
    bias, v_bias = holding_rudder(model, s * dist.bias, 0.0)
    sine, v_sine = holding_rudder(model, s * dist.amplitude, dist.omega)
    amp = math.degrees(abs(sine))
    v_peak = abs(v_bias) + abs(v_sine)
    c, U = model.coefficients, model.speed
    return {
        "bias_deg": math.degrees(bias.real),
        "sine_amp_deg": amp,
        "peak_deg": abs(math.degrees(bias.real)) + amp,
        "p2p_deg": 2.0 * amp,
        "rate_amp_deg_s": dist.omega * amp,
        "rate_rms_deg_s": dist.omega * amp / math.sqrt(2.0),
        # size of the quadratic sway damping against the linear one at the peak sway
        "nonlinear_share": abs(c.Yvv) * v_peak / abs(c.Yuv * U) if v_peak else 0.0,
    }


def ensemble_rows(cfg: Config, stream: int, count: int) -> list[dict[str, Any]]:
    """One row per member of ``stream``: the draw and the rudder it needs."""
    nominal = SwayYawModel.from_settings(cfg.plant)
    rows = []
    for i, case in enumerate(draw_members(cfg, "pid", count, stream)):  # the tuning's plants
        model = case.model
        rudder = model.coefficients.Nuu_delta / nominal.coefficients.Nuu_delta
        needs = member_needs(cfg, model, case.disturbance_scale)
        rows.append(
            {
                "member": i,
                "speed": model.speed,
                "rudder_scale": rudder,
                "dist_scale": case.disturbance_scale,
            }
            | needs
            | verdicts(cfg, needs)
        )
    return rows


def verdicts(cfg: Config, needs: dict[str, float]) -> dict[str, bool]:
    """Which limits the plant's own needs already break (no gains can meet them)."""
    req, plant = cfg.requirements, cfg.plant
    return {
        "position_ok": needs["peak_deg"] < plant.rudder_max_deg,
        "rate_ok": needs["rate_amp_deg_s"] < plant.rudder_rate_max_deg_s,
        "p2p_ok": needs["p2p_deg"] < req.final_rudder_p2p_deg,
        "rate_rms_ok": needs["rate_rms_deg_s"] < req.rudder_rate_rms_deg_s,
    }


def report(cfg: Config) -> dict[str, Any]:
    """Needs of the nominal plant, the tuning members and the held-out members."""
    nominal = member_needs(cfg, SwayYawModel.from_settings(cfg.plant), 1.0)
    return {
        "nominal": nominal | verdicts(cfg, nominal),
        "tuning": ensemble_rows(cfg, TUNING_STREAM, cfg.robust.members),
        "held_out": ensemble_rows(cfg, HELD_OUT_STREAM, cfg.robust.oos_members),
    }


def _table(name: str, rows: list[dict[str, Any]]) -> None:
    print(f"\n{name}: member U m/s, rudder x, dist x | bias, sine amp, peak, p2p deg | "
          "rate amp deg/s | position, rate, p2p, rate-RMS feasible")  # fmt: skip
    for r in rows:
        flags = " ".join(
            "y" if r[k] else "N" for k in ("position_ok", "rate_ok", "p2p_ok", "rate_rms_ok")
        )
        draw = f"{r['speed']:.2f} {r['rudder_scale']:.2f} {r['dist_scale']:.2f}"
        need = (
            f"{r['bias_deg']:+.2f} {r['sine_amp_deg']:.2f} {r['peak_deg']:.2f} {r['p2p_deg']:.2f}"
        )
        print(f"  {r['member']}  {draw} | {need} | {r['rate_amp_deg_s']:.2f} | {flags}")


def main() -> None:
    """Print the tables (and write them as JSON with ``--json``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="engineering")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out = report(load_profile(args.profile))
    n = out["nominal"]
    print(f"nominal: bias {n['bias_deg']:+.2f} deg, sine amp {n['sine_amp_deg']:.2f} deg, "
          f"p2p {n['p2p_deg']:.2f} deg, rate amp {n['rate_amp_deg_s']:.2f} deg/s")  # fmt: skip
    _table("tuning ensemble", out["tuning"])
    _table("held-out ensemble", out["held_out"])
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
