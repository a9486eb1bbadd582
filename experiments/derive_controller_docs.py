"""Write ``docs/controller.md`` from the CasADi derivation and the default config.

Run from the repository root: ``python experiments/derive_controller_docs.py``. The
document is generated, never edited by hand; section 7 (the baselines on the nominal
model) comes from ``experiments/baseline_docs.py``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from baseline_docs import section as baseline_section

import toolbox
from toolbox.config import Config
from toolbox.control.base import NominalModel
from toolbox.symbolic.envelope import load_envelope
from toolbox.symbolic.latex import PRINCIPAL, latex
from toolbox.symbolic.lyapunov import lyapunov_derivative
from toolbox.symbolic.model import derive_sliding
from toolbox.symbolic.report import check_conditions, derivation_for

OUT = Path("docs/controller.md")
ENVELOPE = Path("experiments/configs/envelope.toml")

LAW = """\
## 1. Control law (SPEC section 2, eqs. 11-16)

    e       = ssa(psi - psi_d)                       (smallest signed angle)
    e_dot   = r - psi_d_dot
    x       = lam e + e_dot                           (eq. 16, lam > 0)
    U_eq    = (psi_d_ddot - lam e_dot - C1h r - C2h beta) / C3h
    U_st    = -mu2 |x|^(1/2) sign(x) + nu,   nu_dot = -mu1 sign(x)   (eq. 12)
    delta_c = U_eq + wt U_st                          (eq. 14)

`C1h, C2h, C3h` are the controller's nominal model (the linearisation times
`[controller] nominal_scale`). `nu` is integrated at the controller rate with
conditional integration while the command saturates.
"""

NOTES = """\
## 6. Notes

**Servo lag and chattering.** The derivation takes the rudder equal to its command
(`delta = delta_c`). The real servo (`T_delta` = {T_delta} s) makes `delta` lag
`delta_c`, so the super-twisting term acts through a first-order lag: the relative
degree of `x` is two, not one, and the loop chatters at a frequency set by the lag and
the sample period. The conditions of section 3 do not capture this; it is one source of the
rudder chattering the metrics measure.

**Sufficient, not necessary.** Both conditions are sufficient. A design that fails
them can converge: with loop gains `k2 = Gamma_m mu1 = 1.1 L`, `k1 = Gamma_m mu2 =
1.5 sqrt(L)`, `L = Phi` (the popular choice, Seeber & Horn 2017) both fail, yet the
closed loop converges in simulation (`tests/test_symbolic_conditions.py`). `Phi` is a
supremum over a box whose corners combine states that do not occur together, so it is
conservative; the default gains fail both conditions by a wide margin and still track
the paper's set points.
"""


def _expr(name: str, value: ca.SX, symbols: dict[str, ca.SX]) -> str:
    """One derived expression as display math (rendered from the CasADi expression)."""
    return f"`{name}`:\n\n$$\n{latex(value, symbols)}\n$$\n"


def derivations() -> str:
    """Section 2: the derived expressions, rendered as formulas."""
    model, _ = derivation_for(Config())
    nominal = NominalModel.from_paper_form(model.paper_form)
    der = derive_sliding(model, nominal, ops=PRINCIPAL)
    lyap, _, V_dot = lyapunov_derivative()
    parts = [
        "## 2. Derived expressions (default plant and nominal model)\n",
        "Rendered from the CasADi expressions the checks use (`toolbox.symbolic.latex`:",
        "the SX instruction list replayed on sympy symbols, expanded, numbers rounded to",
        "four digits; the computations keep the exact ones). `kappa` is the rudder",
        "effectiveness of the true plant (true C3 = kappa C3), `delta` the actual rudder;",
        "the heading error is on its principal range (`ssa(e) = e` for `|e| < pi`).\n",
    ]
    for name in ("U_eq", "x_dot", "a", "a_dot", "gamma"):
        parts.append(_expr(name, der.exprs[name], der.symbols))
    parts.append("Moreno-Osorio Lyapunov function `V = zeta^T P zeta`, ")
    parts.append("`zeta = (|x|^(1/2) sign(x), gamma nu + a)`, `k1 = gamma mu2`, `k2 = gamma mu1`,")
    parts.append("`rho = a_dot` (for `zeta1 != 0`):\n")
    parts.append(_expr("V_dot", V_dot, lyap))
    return "\n".join(parts)


def _fmt(v: float) -> str:
    return f"{v:.5g}" if math.isfinite(v) else "inf"


def conditions(rep: dict[str, Any]) -> str:
    """Sections 3 and 4: the conditions and their numbers."""
    g, lv, mo, syn = rep["gains"], rep["levant"], rep["moreno_osorio"], rep["synthesis"]
    arg = ", ".join(f"{k} = {_fmt(v)}" for k, v in rep["Phi_argmax"].items())
    env = ", ".join(f"{k} = {v}" for k, v in rep["envelope"].items())
    return f"""\
## 3. Conditions (SPEC 2.1, eq. 15)

`x_dot = a + gamma U_st`, `x_ddot = a_dot + gamma U_st_dot`, `gamma = kappa C3 wt` in
`[Gamma_m, Gamma_M] = wt C3 [kappa_min, kappa_max]`, `Phi = sup |a_dot|` over the envelope.

Levant (the project's reading of eq. 15):

    mu1 > Phi / Gamma_m
    mu2^2 >= (4 Phi / Gamma_m^2) (Gamma_M mu1 + Phi) / (Gamma_m mu1 - Phi)

Moreno & Osorio (IEEE TAC 57(4), 2012): there is `P = P^T > 0` with

    [[A^T P + P A + Phi^2 C^T C, P B], [B^T P, -1]] < 0,
    A = [[-k1/2, 1/2], [-k2, 0]], B = [0, 1]^T, C = [1, 0]

for every constant `gamma` in `[Gamma_m, Gamma_M]`. By the bounded-real lemma it holds
iff `Phi < Phi_max`, `Phi_max = k2` if `k1^2 >= 4 k2`, else `(k1/4) sqrt(8 k2 - k1^2)`.

## 4. Numbers for the default config and envelope

Envelope (`{ENVELOPE}`): {env}.

- `Phi` <= {_fmt(rep["Phi_upper"])} rad/s^3: the **certified upper bound** the margins
  use (interval branch and bound over the envelope box, {rep["certify_boxes"]} boxes,
  {rep["certify_seconds"]:.1f} s; certified = {rep["certified"]}, i.e. within
  {100 * rep["envelope"]["certify_tol"]:g} % of the best point found)
- best point found `Phi_lower` = {_fmt(rep["Phi_lower"])} rad/s^3 (ipopt,
  {rep["envelope"]["n_starts"]} starts, and the branch and bound's box centres; best random sample
  {_fmt(rep["Phi_sampled"])}), attained at {arg}
- `C3` = {_fmt(rep["C3"])} 1/s^2, `Gamma_m` = {_fmt(rep["Gamma_m"])},
  `Gamma_M` = {_fmt(rep["Gamma_M"])} 1/s^2

| gains (lam, mu1, mu2, wt) | condition | holds | margins |
|---|---|---|---|
| {g["lam"]}, {g["mu1"]}, {g["mu2"]}, {g["wt"]} | Levant | {lv["holds"]} | \
mu1/mu1_req - 1 = {_fmt(lv["mu1_margin"])}, mu2^2/mu2^2_req - 1 = {_fmt(lv["mu2sq_margin"])} |
| same | Moreno-Osorio | {mo["holds"]} | \
Phi_max/Phi - 1 = {_fmt(mo["Phi_margin"])} (Phi_max = {_fmt(mo["Phi_max"])}) |

Levant requires `mu1 > {_fmt(lv["mu1_required"])}`. Minimal gains meeting Levant with the
safety factor {syn["safety_factor"]} (they also meet Moreno-Osorio):
`mu1 = {_fmt(syn["mu1"])}`, `mu2 = {_fmt(syn["mu2"])}` (for lam = {syn["lam"]}, wt = {syn["wt"]}).
"""


BOX = """\
### Every plant of the `[uncertainty]` box (`sosmc conditions --uncertain`)

The numbers above hold for the nominal plant. With `--uncertain` (library:
`check_conditions(cfg, gains, box=True)`, the report's `box`) the true plant's
uncertain numbers become further interval dimensions of the same branch and bound,
so the certificate holds for every plant of the config's `[uncertainty]` box, not
only for sampled draws:

- the surge speed `U` in `speed_range`;
- each hydrodynamic coefficient (added mass, linear and quadratic damping; `m` and
  `Izz` are exact) in its `coefficient_ranges` range;
- the rudder effectiveness `kappa` in `rudder_scale` (it replaces the envelope's
  `kappa_min..kappa_max`: the box states which plants there are);
- the disturbance `d` and its rate: the envelope's ranges times `disturbance_scale`.

The expressions come from the same code: `derive_sliding` runs the law and the plant's
`rhs` on `PlantParameters` whose fields are expressions of the coefficient and speed
symbols (`toolbox.symbolic.box`; the products of `SwayYawModel.parameters`, the 2x2
inverse of the mass matrix in closed form). The controller keeps its nominal model, but
the speed is measured, so the nominal model follows `U`: `C1h, C2h, C3h` are the
linearisation of the nominal coefficients at the speed `U` (`C1h ~ U`, `C2h, C3h ~ U^2`,
times `nominal_scale`) and the law's sideslip is `beta = v / U`. `[Gamma_m, Gamma_M]`
are certified bounds of `gamma = wt kappa C3(U, coefficients)` over the box, the margins
use them with the box's `Phi_upper`, and the synthesised `mu1, mu2` meet Levant's (and
so Moreno-Osorio's) condition for every plant of the box. With many dimensions of
unequal influence the branch and bound bisects the coordinate with the largest
contribution `max |da_dot/dw_j| width_j` to the enclosure's width and centres the
mean-value form at Baumann's optimal point.

Default `[uncertainty]` box, gains as above:

- `Phi` <= {Phi_upper} rad/s^3 over the box (best point {Phi_lower}; certified =
  {certified}; {boxes} boxes, {seconds:.0f} s), against {Phi_nominal} for the nominal plant
- `Gamma_m` = {Gamma_m}, `Gamma_M` = {Gamma_M} 1/s^2 over the box
- Levant holds: {levant}; Moreno-Osorio holds: {mo}
- gains certified for the whole box (safety factor {safety}): `mu1 = {mu1}`, `mu2 = {mu2}`
"""


def box_section(rep: dict[str, Any]) -> str:
    """The certificate over every plant of the default uncertainty box."""
    box = rep["box"]
    syn = box["synthesis"]
    return BOX.format(
        Phi_upper=_fmt(box["Phi_upper"]), Phi_lower=_fmt(box["Phi_lower"]),
        certified=box["certified"], boxes=box["boxes"], seconds=box["seconds"],
        Phi_nominal=_fmt(rep["Phi_upper"]), Gamma_m=_fmt(box["Gamma_m"]),
        Gamma_M=_fmt(box["Gamma_M"]), levant=box["levant"]["holds"],
        mo=box["moreno_osorio"]["holds"], safety=syn["safety_factor"], mu1=_fmt(syn["mu1"]),
        mu2=_fmt(syn["mu2"]),
    )  # fmt: skip


IMPLICIT = """\
## 5. Implicit discretisation (`[controller.sosmc] discretisation = "implicit"`)

At 100 Hz the explicit law (`sign(x_k)`, forward-Euler `nu`) limit-cycles with the
servo lag. The implicit discretisation (Acary and Brogliato 2010; Brogliato, Polyakov
and Efimov 2020 for the super-twisting algorithm) evaluates the set-valued twisting
term at the *predicted* sliding variable instead. With the equivalent control
cancelling the nominal dynamics, `x_dot = gamma U_st` with `gamma = wt C3h`, and the
implicit Euler step of eq. 12 is the generalised equation

$$
\\tilde x = x_k + h \\gamma U_{{st}}, \\quad
U_{{st}} = \\nu_k - \\left(\\mu_2 |\\tilde x|^{{1/2}} + h \\mu_1\\right) \\sigma,
\\quad \\sigma \\in \\operatorname{{Sgn}}(\\tilde x)
$$

(`Sgn` the set-valued sign, `[-1, 1]` at 0). With `s = x_k + h gamma nu_k` and
`t = h^2 gamma mu1` its unique solution is: if `|s| <= t`, `x~ = 0` and `sigma = s / t`
(the surface is reached within the step and the term takes its equivalent value, no
switching); otherwise `sigma = sign(s)` and `y = |x~|^(1/2)` solves
`y^2 + b y + t - |s| = 0`, `b = h gamma mu2`, so `y = (sqrt(b^2 + 4 (|s| - t)) - b) / 2`.
Then `U_st = nu_k - (mu2 y + h mu1) sigma` and `nu_(k+1) = nu_k - h mu1 sigma` (with the
same conditional integration). The law is written branch-free on the operation bundle
(`toolbox.control.sosmc.implicit_twisting`), so the numpy simulator, the compiled
kernel, the step API and tuning all run it. Its command stays finite for any gains.
The eq. 15 conditions of section 3 are continuous-time; they are the same for both
discretisations, and the reports say which one the controller runs.

Measured with the README's SAR-tuned gains (lam, mu1, mu2, wt) = {gains}, the four set
points (`sosmc simulate --json`, per scenario): rudder peak-to-peak over the last 10 s
(`final_rudder_p2p_deg`), the part of it beyond what holding the heading against the
disturbance needs (`final_rudder_p2p_excess_deg`; the need, `holding_rudder_p2p_deg`,
is {need:.3f} deg for the default sine and 0 for the bias alone,
`toolbox.requirements.holding_p2p`) and rudder travel (`rudder_tv_deg`):

| noise | disturbance | law | RMSE deg | rudder p2p, deg | p2p beyond need, deg | travel, deg |
|---|---|---|---|---|---|---|
{rows}

Without noise and with the constant part of the disturbance alone, the implicit law's
rudder comes to rest: its peak-to-peak is more than 10^{bias_decades} times smaller than
the explicit law's. With the default sine disturbance the rudder must follow the sine, so
the total peak-to-peak cannot fall below the need: the implicit law moves
{sine_implicit:.2f} deg against the explicit law's {sine_explicit:.1f} deg (at least
{sine_ratio:.1f} times smaller), and the part beyond the need, the chattering, is at
least {excess_ratio:.0f} times smaller; the travel is at least {tv_ratio:.0f} times smaller,
for the same RMSE. Sensor noise moves the measured sliding variable by more than the implicit
law's band `t = h^2 gamma mu1` (about 0.002 rad/s here), so with noise the rudder
chatters again with either law; a noise-aware filter or a larger band is then needed.
"""


def _implicit_frames(gains: list[float]) -> dict[tuple[bool, str, str], Any]:
    """``simulate`` frames by (noise, disturbance, law): explicit vs implicit, with and
    without noise, constant and sine disturbance."""
    from dataclasses import replace

    from toolbox.sim.signals import SensorSettings

    frames = {}
    for noise in (False, True):
        for amplitude in (0.0, 0.05):
            for disc in ("explicit", "implicit"):
                cfg = Config()
                sosmc = replace(cfg.controller.sosmc, discretisation=disc)
                cfg = replace(
                    cfg,
                    controller=replace(cfg.controller, sosmc=sosmc),
                    disturbance=replace(cfg.disturbance, amplitude=amplitude),
                    sensors=cfg.sensors if noise else SensorSettings(0.0, 0.0, 0.0),
                )
                dist = "bias + sine" if amplitude else "bias only"
                frames[noise, dist, disc] = toolbox.simulate(cfg, gains=gains).to_frame()
    return frames


def _implicit_rows(frames: dict[tuple[bool, str, str], Any]) -> str:
    """Table rows of :func:`_implicit_frames`."""
    rows = []
    for (noise, dist, disc), f in frames.items():
        cells = [
            "default" if noise else "none",
            dist,
            disc,
            ", ".join(f"{v:.3f}" for v in f["rmse_deg"]),
            ", ".join(f"{v:.3g}" for v in f["final_rudder_p2p_deg"]),
            ", ".join(f"{v:.3g}" for v in f["final_rudder_p2p_excess_deg"]),
            ", ".join(f"{v:.0f}" for v in np.round(f["rudder_tv_deg"])),
        ]
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _ratio(frames: dict[tuple[bool, str, str], Any], dist: str, column: str) -> float:
    """Smallest explicit / implicit ratio of ``column`` over the set points, without noise."""
    explicit, implicit = frames[False, dist, "explicit"], frames[False, dist, "implicit"]
    return float(np.min(explicit[column].to_numpy() / np.abs(implicit[column].to_numpy())))


def implicit_section() -> str:
    """Section 5: the implicit discretisation and its measured effect."""
    gains = [2.682, 3.132, 4.702, 4.196]
    frames = _implicit_frames(gains)
    sine = "bias + sine"
    p2p = "final_rudder_p2p_deg"
    return IMPLICIT.format(
        gains=", ".join(map(str, gains)),
        rows=_implicit_rows(frames),
        need=float(frames[False, sine, "implicit"]["holding_rudder_p2p_deg"].iloc[0]),
        bias_decades=math.floor(math.log10(_ratio(frames, "bias only", p2p))),
        sine_implicit=float(frames[False, sine, "implicit"][p2p].max()),
        sine_explicit=float(frames[False, sine, "explicit"][p2p].min()),
        sine_ratio=_ratio(frames, sine, p2p),
        excess_ratio=_ratio(frames, sine, "final_rudder_p2p_excess_deg"),
        tv_ratio=min(_ratio(frames, d, "rudder_tv_deg") for d in ("bias only", sine)),
    )


def main() -> None:
    """Derive, evaluate and write the document."""
    cfg = Config()
    rep = check_conditions(cfg, envelope=load_envelope(ENVELOPE), box=True).to_dict()
    head = "# Heading controllers: the super-twisting law and the baselines\n\n"
    head += "Generated by `experiments/derive_controller_docs.py`; do not edit by hand.\n\n"
    notes = NOTES.format(T_delta=cfg.plant.rudder_time_constant)
    parts = [LAW, derivations(), conditions(rep), box_section(rep), implicit_section(), notes]
    parts.append(baseline_section())
    OUT.write_text(head + "\n".join(parts))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
