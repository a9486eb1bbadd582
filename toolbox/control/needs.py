"""What a law reads besides its gains: measured signals, reference, nominal model, settings.

``sosmc compare-laws`` and ``docs/design.md`` say what each law needs, so that laws
are compared on stated terms. :func:`law_needs` reads it off the law object (its
kind and settings), not off a table kept beside the laws::

    law_needs(law)["model"]   # e.g. ['C1h', 'C2h', 'C3h at the measured speed U']
"""

from __future__ import annotations

from typing import Any

from toolbox.control.base import HeadingLaw

#: The law settings reported, when the law has them.
SETTINGS: tuple[str, ...] = ("discretisation", "switching", "schedule", "feedforward")


def uses_model(law: HeadingLaw) -> bool:
    """True when the law reads the nominal model (the sliding-mode laws always; PID
    when scheduled or fed forward)."""
    if law.name != "pid":
        return True
    return (
        getattr(law, "schedule", "none") != "none" or getattr(law, "feedforward", "none") != "none"
    )


def _model_terms(law: HeadingLaw) -> list[str]:
    """The nominal-model numbers the law reads, in the order they appear in it."""
    if not uses_model(law):
        return []
    use_beta = bool(getattr(law, "use_beta", True))
    ff = getattr(law, "feedforward", "none")
    if law.name == "pid" and ff != "model":
        terms = ["C3h"]  # the schedule and the reference feed-forward divide by C3h alone
    else:
        terms = ["C1h", "C2h", "C3h"] if use_beta else ["C1h", "C3h"]
    terms[-1] += " at the measured speed U"
    if getattr(law, "schedule", "none") == "speed":
        terms.append("C3h at the design speed")
    return terms


def _measured(law: HeadingLaw) -> list[str]:
    """Measured signals: heading and yaw rate always, sideslip where the model needs it."""
    terms = _model_terms(law)
    beta = any(t.startswith("C2h") for t in terms)
    return ["psi", "r", "beta"] if beta else ["psi", "r"]


def _reference(law: HeadingLaw) -> list[str]:
    """Reference signals: psi_d and psi_d_dot always, psi_d_ddot where fed forward."""
    fed = law.name != "pid" or getattr(law, "feedforward", "none") != "none"
    return ["psi_d", "psi_d_dot", "psi_d_ddot"] if fed else ["psi_d", "psi_d_dot"]


def law_needs(law: HeadingLaw) -> dict[str, Any]:
    """What ``law`` reads besides its gains.

    Returns
    -------
    dict
        ``gains`` (names), ``measured`` (signals), ``reference`` (signals), ``model``
        (nominal-model numbers; empty for the plain PID) and ``settings`` (the law's
        :data:`SETTINGS` it has, by name).
    """
    settings = {k: getattr(law, k) for k in SETTINGS if hasattr(law, k)}
    return {
        "gains": list(law.gain_names),
        "measured": _measured(law),
        "reference": _reference(law),
        "model": _model_terms(law),
        "settings": settings,
    }


def needs_text(needs: dict[str, Any]) -> str:
    """One line: ``measured psi, r, beta; reference ...; model ...; settings k = v``."""
    parts = [
        f"measured {', '.join(needs['measured'])}",
        f"reference {', '.join(needs['reference'])}",
        f"model {', '.join(needs['model'])}" if needs["model"] else "no model",
    ]
    if needs["settings"]:
        parts.append(", ".join(f"{k} {v}" for k, v in needs["settings"].items()))
    return "; ".join(parts)
