"""The eq. 15 analysis of one configuration, envelope and gain set, as a result object.

::

    import toolbox
    rep = toolbox.check_conditions(gains=[2.68, 3.13, 4.70, 4.20])
    rep.levant["holds"], rep.moreno_osorio["Phi_margin"]
    rep.to_frame()          # one row per condition
    rep.to_dict()           # what `sosmc conditions --json` prints
    toolbox.check_conditions(cfg, gains, box=True).box   # every plant of [uncertainty]

Shared by ``sosmc conditions``, ``sosmc tune`` and the script that writes
``docs/controller.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from toolbox.config import Config, require_config
from toolbox.control.arguments import one_row
from toolbox.control.base import NominalModel
from toolbox.control.factory import default_gains, make_law
from toolbox.errors import ConfigError
from toolbox.plant.model import SwayYawModel
from toolbox.symbolic.conditions import (
    PhiBound,
    gamma_range,
    levant_check,
    moreno_osorio_check,
    sup_a_dot,
    synthesise,
)
from toolbox.symbolic.envelope import Envelope, load_envelope
from toolbox.symbolic.model import ENVELOPE_VARIABLES, SlidingDerivation, derive_sliding
from toolbox.symbolic.report_cache import cached, default_directory

if TYPE_CHECKING:
    import pandas as pd

    from toolbox.symbolic.box_report import BoxCertificate
    from toolbox.symbolic.certify import SupBound


def derivation_for(cfg: Config) -> tuple[SwayYawModel, SlidingDerivation]:
    """The plant of ``cfg`` and its sliding derivation with the configured nominal model."""
    model = SwayYawModel.from_settings(cfg.plant)
    nominal = NominalModel.from_paper_form(
        model.paper_form,
        cfg.controller.nominal_scale,  # type: ignore[arg-type]
    )
    return model, derive_sliding(model, nominal, cfg.controller.use_beta)


@dataclass(frozen=True)
class ConditionsReport:
    """Phi, the gamma range and both sufficient conditions for one set of gains.

    Attributes
    ----------
    gains : dict of str to float
        ``lam, mu1, mu2, wt`` checked.
    discretisation : str
        The controller's discretisation (``explicit`` or ``implicit``); the
        conditions themselves are continuous-time.
    Phi : float
        The ``Phi`` the margins use: ``Phi_upper``, rad/s^3.
    Phi_lower : float
        ``sup |a_dot|`` found at a point (multi-start NLP and the branch and bound's
        box centres): a lower bound of the supremum, rad/s^3.
    Phi_upper : float
        Certified upper bound of ``sup |a_dot|`` over the envelope (interval branch
        and bound, :mod:`toolbox.symbolic.certify`), rad/s^3.
    certified : bool
        ``Phi_upper <= (1 + certify_tol) Phi_lower``.
    Phi_argmax : dict of str to float
        Where ``Phi_lower`` is attained (SI units).
    Phi_sampled : float
        Largest ``|a_dot|`` of the random samples alone, rad/s^3.
    nlp_seconds, certify_seconds : float
        Wall times of the NLP search and of the branch and bound, s.
    certify_boxes : int
        Boxes the branch and bound enclosed.
    C3, Gamma_m, Gamma_M : float
        Nominal rudder effectiveness and ``wt C3 (kappa_min, kappa_max)``, 1/s^2.
    levant, moreno_osorio : dict
        ``holds`` and the margins of each condition (see :mod:`toolbox.symbolic.conditions`).
    synthesis : dict
        The smallest ``mu1, mu2`` meeting Levant's condition, with the safety factor.
    envelope : dict
        The envelope's settings.
    box : BoxCertificate or None
        The certificate over every plant of the ``[uncertainty]`` box
        (:mod:`toolbox.symbolic.box_report`), when asked for; absent otherwise.
    """

    gains: dict[str, float]
    discretisation: str
    Phi: float
    Phi_lower: float
    Phi_upper: float
    certified: bool
    Phi_argmax: dict[str, float]
    Phi_sampled: float
    nlp_seconds: float
    certify_seconds: float
    certify_boxes: int
    C3: float
    Gamma_m: float
    Gamma_M: float
    levant: dict[str, Any]
    moreno_osorio: dict[str, Any]
    synthesis: dict[str, float]
    envelope: dict[str, Any]
    box: BoxCertificate | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain values, as ``sosmc conditions --json`` prints them (``box`` only when set)."""
        out = asdict(self)
        if self.box is None:
            del out["box"]
        return out

    def to_frame(self) -> pd.DataFrame:
        """One row per condition: ``holds`` and its margins (index ``condition``)."""
        import pandas as pd

        lv, mo = self.levant, self.moreno_osorio
        rows = [
            {"condition": "levant", "holds": lv["holds"], "margin": lv["mu1_margin"],
             "margin_2": lv["mu2sq_margin"]},
            {"condition": "moreno_osorio", "holds": mo["holds"], "margin": mo["Phi_margin"],
             "margin_2": float("nan")},
        ]  # fmt: skip
        return pd.DataFrame(rows).set_index("condition")


def certified_phi(der: SlidingDerivation, env: Envelope, lam: float, nlp: PhiBound) -> SupBound:
    """Certified bounds of ``sup |a_dot|`` over ``env``, started from the NLP's best point."""
    from toolbox.symbolic.certify import certify_sup_abs  # mpmath: only when not cached

    lo, hi = env.bounds()
    a_dot = ca.substitute(der.exprs["a_dot"], der.symbols["lam"], lam)
    start = np.array([nlp.argmax[n] for n in ENVELOPE_VARIABLES])
    return certify_sup_abs(
        a_dot, der.w, lo, hi, nlp.Phi, start, env.certify_tol, env.certify_max_boxes
    )


def check_conditions(
    cfg: Config | None = None,
    gains: ArrayLike | None = None,
    envelope: Envelope | str | None = None,
    box: bool = False,
    cache: bool = True,
) -> ConditionsReport:
    """Phi, Gamma_m, Gamma_M, both conditions for ``gains`` and the synthesised gains.

    Parameters
    ----------
    cfg : Config, optional
        Plant and controller settings (nominal model, ``use_beta``); default built-in.
    gains : array_like, shape (4,), optional
        ``(lam, mu1, mu2, wt)``: 1/s, rad/s^2-scaled, -, -; default ``[controller.sosmc]``.
    envelope : Envelope or path, optional
        Operating envelope of the ``sup |a_dot|`` search (default: the built-in one).
    box : bool
        Also certify every plant of ``cfg.uncertainty`` (the report's ``box``;
        :func:`toolbox.symbolic.box_report.certify_box`; not cached).
    cache : bool
        Read and store the report (without ``box``) in the on-disk cache
        (:mod:`toolbox.symbolic.report_cache`); ``False`` always computes.
    """
    cfg = require_config(cfg, "check_conditions")
    for key, value in (("box", box), ("cache", cache)):
        if not isinstance(value, bool):
            raise ConfigError(f"check_conditions: {key} = {value!r:.40} must be True or False")
    env = envelope if isinstance(envelope, Envelope) else load_envelope(envelope)
    model, der = derivation_for(cfg)
    law: Any = make_law(cfg.controller, model, "sosmc")  # SuperTwisting: its discretisation
    chosen = default_gains(cfg.controller, "sosmc") if gains is None else gains
    g = one_row(law, chosen, "check_conditions")
    lam, mu1, mu2, wt = (float(v) for v in g[0])
    # serialised, not printed: CasADi prints constants to 6 digits, which would let
    # two plants a hair apart share an entry
    a_dot = ca.Function("a_dot", [der.w, der.symbols["lam"]], [der.exprs["a_dot"]])
    inputs = {
        "a_dot": a_dot.serialize(),
        "gains": [lam, mu1, mu2, wt],
        "C3": model.paper_form.C3,
        "discretisation": law.discretisation,
        "envelope": asdict(env),
    }

    def compute() -> dict[str, Any]:
        return _report(model, der, env, law.discretisation, (lam, mu1, mu2, wt)).to_dict()

    rep = ConditionsReport(**cached(inputs, compute, default_directory() if cache else None))
    if box:
        rep = replace(rep, box=_box_certificate(cfg, model, env, (lam, mu1, mu2, wt)))
    return rep


def _report(
    model: SwayYawModel,
    der: SlidingDerivation,
    env: Envelope,
    discretisation: str,
    gains: tuple[float, float, float, float],
) -> ConditionsReport:
    """The eq. 15 analysis itself (NLP, certified bound, both conditions, synthesis)."""
    lam, mu1, mu2, wt = gains
    bound = sup_a_dot(der, env, lam)
    cert = certified_phi(der, env, lam, bound)
    Phi = cert.upper
    Gamma_m, Gamma_M = gamma_range(model.paper_form.C3, wt, env)
    mu1_s, mu2_s = synthesise(Phi, Gamma_m, Gamma_M, env.safety_factor)
    synthesis = {"safety_factor": env.safety_factor, "lam": lam, "mu1": mu1_s, "mu2": mu2_s,
                 "wt": wt}  # fmt: skip
    return ConditionsReport(
        gains={"lam": lam, "mu1": mu1, "mu2": mu2, "wt": wt},
        discretisation=discretisation,
        Phi=Phi,
        Phi_lower=cert.lower,
        Phi_upper=cert.upper,
        certified=cert.certified,
        Phi_argmax=dict(zip(ENVELOPE_VARIABLES, map(float, cert.argmax), strict=True)),
        Phi_sampled=bound.sampled_max,
        nlp_seconds=bound.seconds,
        certify_seconds=cert.seconds,
        certify_boxes=cert.boxes,
        C3=model.paper_form.C3,
        Gamma_m=Gamma_m,
        Gamma_M=Gamma_M,
        levant=levant_check(Phi, Gamma_m, Gamma_M, mu1, mu2),
        moreno_osorio=moreno_osorio_check(Phi, Gamma_m, Gamma_M, mu1, mu2),
        synthesis=synthesis,
        envelope=asdict(env),
    )


def _box_certificate(
    cfg: Config, model: SwayYawModel, env: Envelope, gains: tuple[float, float, float, float]
) -> BoxCertificate:
    """:func:`certify_box` with the controller settings and ``[uncertainty]`` of ``cfg``."""
    from toolbox.symbolic.box_report import certify_box

    scale = tuple(cfg.controller.nominal_scale)
    return certify_box(model, scale, cfg.controller.use_beta, cfg.uncertainty, env, gains)
