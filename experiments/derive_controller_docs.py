"""Write ``docs/controller.md`` from the CasADi derivation and the default config.

Run from the repository root: ``python experiments/derive_controller_docs.py``. The
document is generated, never edited by hand.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import casadi as ca

from toolbox.config import Config
from toolbox.symbolic.envelope import load_envelope
from toolbox.symbolic.lyapunov import lyapunov_derivative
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
## 5. Notes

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


def _expr(name: str, value: ca.SX) -> str:
    """One derived expression as a fenced block (CasADi's printout)."""
    return f"`{name}`:\n\n```text\n{value}\n```\n"


def derivations() -> str:
    """Section 2: the CasADi expressions."""
    _, der = derivation_for(Config())
    _, _, V_dot = lyapunov_derivative()
    parts = [
        "## 2. Derived expressions (CasADi, default plant and nominal model)\n",
        "Printed by CasADi (`@k` are shared subexpressions). `kappa` is the rudder",
        "effectiveness of the true plant (true C3 = kappa C3); `delta` the actual rudder.\n",
    ]
    for name in ("x_dot", "x_ddot", "a", "a_dot", "gamma", "U_eq"):
        parts.append(_expr(name, der.exprs[name]))
    parts.append("Moreno-Osorio Lyapunov function `V = zeta^T P zeta`, ")
    parts.append("`zeta = (|x|^(1/2) sign(x), gamma nu + a)`, `k1 = gamma mu2`, `k2 = gamma mu1`,")
    parts.append("`rho = a_dot`:\n")
    parts.append(_expr("V_dot", V_dot))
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

- `Phi` = {_fmt(rep["Phi"])} rad/s^3 (ipopt, {rep["envelope"]["n_starts"]} starts;
  best random sample {_fmt(rep["Phi_sampled"])}), attained at {arg}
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


def main() -> None:
    """Derive, evaluate and write the document."""
    cfg = Config()
    rep = check_conditions(cfg, envelope=load_envelope(ENVELOPE)).to_dict()
    head = "# Super-twisting heading controller\n\n"
    head += "Generated by `experiments/derive_controller_docs.py`; do not edit by hand.\n\n"
    notes = NOTES.format(T_delta=cfg.plant.rudder_time_constant)
    OUT.write_text(head + "\n".join([LAW, derivations(), conditions(rep), notes]))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
