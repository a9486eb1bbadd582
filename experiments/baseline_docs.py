"""Section 7 of ``docs/controller.md``: the PID and first-order SMC on the nominal model.

Used by ``experiments/derive_controller_docs.py`` (run that one). The equations are
rendered from the laws' own ``control()`` on CasADi symbols with the nominal model
written as a function of the speed ``U``; the tables are simulations on the numpy
reference path (the nominal plant at several surge speeds).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import casadi as ca
import numpy as np

from toolbox.config import Config
from toolbox.control.base import Measurement, NominalModel, Reference
from toolbox.control.factory import make_law
from toolbox.plant.model import SwayYawModel
from toolbox.profiles import load_profile
from toolbox.sim.setup import build_closed_loop
from toolbox.sim.signals import SensorSettings
from toolbox.symbolic.latex import PRINCIPAL, latex

SPEEDS = (1.0, 1.25, 1.5, 1.75, 2.0)
#: Moderate PID gains (kp, ki, kd): the 10 deg step never saturates the rudder.
PID_GAINS = [0.5, 0.05, 1.5]
#: The first-order SMC's engineering tuning, scheduled (lam, k, phi): see docs/design.md.
FOSMC_GAINS = [0.29, 0.875, 0.047]
PID_FORMS = (("none", "none"), ("speed", "none"), ("none", "model"), ("speed", "model"))

TEXT = """\
## 7. The baselines on the same nominal model (`[controller.pid]`, `[controller.fosmc]`)

The super-twisting law reads the nominal model `C1h, C2h, C3h` at the measured speed
`U` (the linearisation of the nominal coefficients at `U`, times `nominal_scale`:
`C1h ~ U`, `C2h, C3h ~ U^2`; in a plant ensemble, each member's own speed). The
baselines can read the same numbers (`toolbox.control.schedule`, written once on
plain arithmetic, so the numpy path, the compiled kernel, the symbolic layer and the
step API run the same law):

    sigma    = C3h_design / C3h(U)           schedule = "speed"  (1 with "none")     [-]
    delta_ff = psi_d_ddot / C3h                           feedforward = "reference"  [rad]
             = (psi_d_ddot - C1h r - C2h beta) / C3h      feedforward = "model"      [rad]
             = 0                                          feedforward = "none"

    PID:   delta_c = delta_ff - sigma (kp e + ki I + kd e_dot),   I_dot = e
           kp [rad/rad], ki [1/s], kd [s]: the gains at the design speed U_design
    SMC-1: delta_c = U_eq - sigma k s(x / phi),   x = lam e + e_dot
           lam [1/s], phi [rad/s], k [rad] at U_design; k C3h_design [rad/s^2] is the
           switching term's yaw acceleration, which sigma k = k C3h_design / C3h(U)
           turns into rudder

`C3h_design` is the nominal rudder effectiveness at the design speed `U_design =
[controller] design_speed` ({U_design} m/s, {C3h_design:.4f} 1/s^2 here), from the same
coefficients and `nominal_scale` (the step API's and the export's `C3h0` is the model at
the speed it was built for, another number in general). On the speed-scaled model
`sigma = (U_design/U)^2`, and at `U = U_design` `sigma = 1` exactly, so a
scheduled law reproduces the unscheduled one bit for bit there. The `model`
feed-forward is the super-twisting `U_eq` without its `lam e_dot` term: the same
information; `C2h beta` only with `[controller] use_beta`. PID's anti-windup freezes
`I` as before (`sigma > 0` keeps the sign with which `I` enters `delta_c`). The
defaults (`none`, `none`) are the plain laws of the `paper` profile; the `engineering`
profile runs PID with `schedule = "speed"`, `feedforward = "model"` and the
first-order SMC with `schedule = "speed"`.

Rendered from the laws' `control()` on CasADi symbols, the nominal model written as a
function of `U` (engineering settings, default plant; `I` the integral of `e`):

PID, `delta_c`:

$$
{pid}
$$

First-order SMC, switching term `-sigma k sat(x / phi)`:

$$
{fosmc}
$$

(`4.233 beta` is `-C2h beta / C3h`, the same at every speed since both scale with
`U^2`; the yaw damping's `-C1h r / C3h` falls as `1/U`.)

**Step response over the speed range.** A 10 deg step on the nominal plant at each
speed, no sensor noise, no disturbance, no rudder rate limit, PID gains
(kp, ki, kd) = {pid_gains} (the rudder never saturates): overshoot %, settling time s.

| schedule | feed-forward | {speed_heads} |
|---|---|{speed_rule}
{pid_rows}

The plain PID's overshoot changes by {plain_spread:.0f} points over 1-2 m/s (its loop
gain follows `C3 ~ U^2`). The schedule alone does not make the response speed-invariant:
it holds the rudder's yaw acceleration per unit of error constant, but the hull's
damping (`C1 ~ U`) and Munk moment (`C2 beta ~ U^2`) are left to the feedback. With the
model feed-forward too, the loop sees `e_ddot = -C3h_design (kp e + ki I + kd e_dot)` on the
nominal model at every speed, and overshoot and settling stay within {inv_over:.2f}
points and {inv_settle:.2f} s (`tests/test_schedule.py` checks this).

**First-order SMC with the rate-limited rudder.** Its equivalent control already
follows the speed, so on the nominal plant its reaching and sliding are the same at
every speed; its switching term is a rudder amplitude, so the boundary layer's slope
in yaw acceleration, `C3(U) k / phi`, grows with `U^2`. With the 20 deg/s rudder and
the default noise and disturbance, gains (lam, k, phi) = {fo_gains}, set point 1:
overshoot %, RMS rudder rate deg/s, rudder peak-to-peak in the last 10 s deg.

| schedule | {speed_heads3} |
|---|{speed_rule3}
{fo_rows}

Unscheduled, the layer's slope at 2 m/s drives the rate-limited rudder into a limit
cycle; scheduled, the slope is that of the design speed at every speed (at 1 m/s it
moves the rudder more, since `k` is then 2.25 times larger in rudder).
"""


def _symbols() -> dict[str, ca.SX]:
    """Scalar symbols of the rendered expressions, by name (``docs/symbols.md``)."""
    names = ["e", "r", "beta", "psi_d_dot", "psi_d_ddot", "I", "U"]
    names += ["k_p", "k_i", "k_d", "lam", "k", "phi"]
    return {n: ca.SX.sym(n) for n in names}


def rendered() -> tuple[str, str, float, float]:
    """LaTeX of the engineering PID's command and the first-order SMC's switching term
    with the nominal model a function of ``U``; also ``U_design`` and ``C3h_design``."""
    cfg = load_profile("engineering")
    model = SwayYawModel.from_settings(cfg.plant)
    sym = _symbols()
    u0 = cfg.controller.design_speed
    pid = make_law(cfg.controller, model, "pid")
    n0, q = pid.nominal, sym["U"] / u0
    nominal = NominalModel(n0.C1h * q, n0.C2h * q * q, n0.C3h * q * q)
    meas = Measurement(sym["e"], sym["r"], sym["beta"])
    ref = Reference(0.0, sym["psi_d_dot"], sym["psi_d_ddot"])
    gains = [sym["k_p"], sym["k_i"], sym["k_d"]]
    delta_c, _, _ = replace(pid, nominal=nominal).control(gains, sym["I"], meas, ref, PRINCIPAL)
    fo = replace(make_law(cfg.controller, model, "fosmc"), nominal=nominal)
    _, _, aux = fo.control([sym["lam"], sym["k"], sym["phi"]], None, meas, ref, PRINCIPAL)
    return latex(delta_c, sym), latex(aux["u_st"], sym), u0, pid.design_C3h


def _loop(kind: str, speed: float, schedule: str, feedforward: str, quiet: bool) -> Any:
    """The default problem with law ``kind`` at ``speed`` on set point 1 (see :func:`_metrics`)."""
    cfg = Config()
    c = cfg.controller
    ctrl = replace(
        c,
        pid=replace(c.pid, schedule=schedule, feedforward=feedforward),
        fosmc=replace(c.fosmc, schedule=schedule),
    )
    if quiet:
        plant = replace(cfg.plant, speed=speed)
        cfg = replace(
            cfg,
            sensors=SensorSettings(0.0, 0.0, 0.0),
            disturbance=replace(cfg.disturbance, bias=0.0, amplitude=0.0),
        )
    else:
        plant = replace(cfg.plant, speed=speed, rudder_rate_max_deg_s=20.0)
    return build_closed_loop(replace(cfg, controller=ctrl, plant=plant), kind, ("setpoint1",))


def _metrics(
    kind: str, speed: float, form: tuple[str, str], gains: list[float], quiet: bool
) -> dict[str, float]:
    """Set point 1's metrics of one candidate at ``speed`` (``quiet``: no noise, no
    disturbance, no rate limit; else the default noise and disturbance, 20 deg/s)."""
    cl = _loop(kind, speed, *form, quiet)
    return {k: float(v[0]) for k, v in cl.metrics(cl.simulate(np.array([gains])))[0].items()}


def section() -> str:
    """Section 7 as markdown."""
    pid_tex, fo_tex, u0, c3h0 = rendered()
    pid = {f: [_metrics("pid", u, f, PID_GAINS, True) for u in SPEEDS] for f in PID_FORMS}
    pid_rows = [
        f"| {f[0]} | {f[1]} | "
        + " | ".join(f"{m['overshoot_pct']:.1f}, {m['settling_time_s']:.2f}" for m in ms)
        + " |"
        for f, ms in pid.items()
    ]
    fo = {
        s: [_metrics("fosmc", u, (s, "none"), FOSMC_GAINS, False) for u in SPEEDS[::2]]
        for s in ("none", "speed")
    }
    fo_rows = [
        f"| {s} | "
        + " | ".join(
            f"{m['overshoot_pct']:.1f}, {m['rudder_rate_rms_deg_s']:.1f}, "
            f"{m['final_rudder_p2p_deg']:.2f}"
            for m in ms
        )
        + " |"
        for s, ms in fo.items()
    ]
    inv = np.array([[m["overshoot_pct"], m["settling_time_s"]] for m in pid["speed", "model"]])
    plain = [m["overshoot_pct"] for m in pid["none", "none"]]
    return TEXT.format(
        U_design=u0,
        C3h_design=c3h0,
        pid=pid_tex,
        fosmc=fo_tex,
        pid_gains=", ".join(map(str, PID_GAINS)),
        fo_gains=", ".join(map(str, FOSMC_GAINS)),
        speed_heads=" | ".join(f"{u} m/s" for u in SPEEDS),
        speed_rule="---|" * len(SPEEDS),
        speed_heads3=" | ".join(f"{u} m/s" for u in SPEEDS[::2]),
        speed_rule3="---|" * len(SPEEDS[::2]),
        pid_rows="\n".join(pid_rows),
        fo_rows="\n".join(fo_rows),
        plain_spread=float(np.ptp(plain)),
        inv_over=float(np.ptp(inv[:, 0])),
        inv_settle=float(np.ptp(inv[:, 1])),
    )
