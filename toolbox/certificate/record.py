"""Record a certificate into a run: one ``/certificate/plants`` message per plant."""

from __future__ import annotations

from typing import Any

import numpy as np

from toolbox.certificate.result import CertificateResult
from toolbox.recording.recorder import RunRecorder

#: Scenario label of the certificate topic.
CERTIFICATE_SCENARIO = "certificate"
#: Plant fields of ``/certificate/plants`` besides the requirement values.
PLANT_FIELDS = ("plant", "noise_seed", "speed", "rudder_scale", "disturbance_scale")


def certificate_metrics(cert: CertificateResult) -> dict[str, Any]:
    """Run metrics of a certificate: plants, violations, bound and verdicts."""
    return {
        "certificate_plants": cert.size,
        "certificate_violations": cert.violations,
        "violation_rate_upper": cert.violation_rate_upper,
        "certified": cert.certified,
        "deployable": cert.deployable,
    }


def record_certificate(rec: RunRecorder, cert: CertificateResult) -> None:
    """``/certificate/plants``: per plant its factors, J, diverged, violates and each
    requirement's worst value over the scenarios; plus :func:`certificate_metrics`."""
    rep, n = cert.report, cert.size
    fields: dict[str, Any] = {k: np.array([p[k] for p in cert.plants]) for k in PLANT_FIELDS}
    fields.update(
        cost=cert.costs,
        diverged=cert.diverged,
        violates=cert.violating,
        **{name: rep.value[r] for r, name in enumerate(rep.names)},
    )
    # The time axis is the plant index, so a viewer plots each value against the plant.
    t = np.arange(n, dtype=float)
    rec.write_signals("/certificate/plants", CERTIFICATE_SCENARIO, t, fields)
    rec.set_metrics(certificate_metrics(cert))
