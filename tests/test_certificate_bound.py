"""The Clopper-Pearson bound is, bit for bit, the beta quantile of scipy.stats."""

from __future__ import annotations

import pytest
from scipy.stats import beta

from toolbox.certificate.stats import violation_rate_upper


@pytest.mark.parametrize("confidence", [0.9, 0.99, 0.999])
def test_bound_is_the_beta_quantile(confidence: float) -> None:
    for plants in (1, 2, 7, 90, 91, 300, 700):
        for k in range(plants):
            expected = float(beta.ppf(confidence, k + 1, plants - k))
            assert violation_rate_upper(k, plants, confidence) == expected, (k, plants)
        assert violation_rate_upper(plants, plants, confidence) == 1.0
