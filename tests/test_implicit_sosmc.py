"""The implicitly discretised super-twisting law: it solves its generalised equation,
and it removes the discretisation chattering without a boundary layer."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import toolbox
from toolbox.control.sosmc import implicit_twisting
from toolbox.sim.signals import SensorSettings

#: The README's SAR-tuned gains (they limit-cycle with the explicit law).
TUNED = [2.682, 3.132, 4.702, 4.196]


def test_implicit_term_solves_the_generalised_equation() -> None:
    rng = np.random.default_rng(0)
    n, h = 2000, 0.01
    x = rng.normal(0.0, 0.05, n) * rng.choice([1e-3, 1.0, 10.0], n)
    nu = rng.normal(0.0, 0.1, n)
    mu1, mu2, gamma = rng.uniform(0.1, 5, n), rng.uniform(0.1, 5, n), rng.uniform(0.5, 8, n)
    sigma, u_st = implicit_twisting(x, nu, mu1, mu2, gamma, h)
    x_next = x + h * gamma * u_st  # the nominal prediction the law solves for
    root = np.sqrt(np.abs(x_next))
    # U_st = -mu2 |x~|^(1/2) sigma + nu - h mu1 sigma, sigma in Sgn(x~)
    # (sqrt of the rounded x~ near 0 is only good to ~sqrt(eps |x|))
    np.testing.assert_allclose(u_st, -mu2 * root * sigma + nu - h * mu1 * sigma, atol=1e-6)
    moving = np.abs(x_next) > 1e-12
    np.testing.assert_array_equal(sigma[moving], np.sign(x_next[moving]))
    assert np.all(np.abs(sigma) <= 1.0)
    assert (~moving).sum() > 100, "some samples land on the surface within one step"


def _config(discretisation: str, amplitude: float) -> toolbox.Config:
    cfg = toolbox.Config()
    ctl = replace(
        cfg.controller, sosmc=replace(cfg.controller.sosmc, discretisation=discretisation)
    )
    dist = replace(cfg.disturbance, amplitude=amplitude)
    return replace(cfg, controller=ctl, disturbance=dist, sensors=SensorSettings(0.0, 0.0, 0.0))


@pytest.mark.parametrize("amplitude", [0.0, 0.05])
def test_implicit_law_stops_the_limit_cycle_for_the_same_rmse(amplitude: float) -> None:
    explicit = toolbox.simulate(_config("explicit", amplitude), gains=TUNED).to_frame()
    implicit = toolbox.simulate(_config("implicit", amplitude), gains=TUNED).to_frame()
    np.testing.assert_allclose(implicit["rmse_deg"], explicit["rmse_deg"], rtol=0.01)
    assert (explicit["final_rudder_p2p_deg"] > 10.0).all(), "explicit: a limit cycle"
    if amplitude == 0.0:  # a constant disturbance: the rudder comes to rest
        assert (implicit["final_rudder_p2p_deg"] < 0.1 * explicit["final_rudder_p2p_deg"]).all()
        assert (implicit["final_rudder_p2p_deg"] < 0.01).all()
    else:  # a sine disturbance: the rudder follows it, nothing more
        assert (implicit["final_rudder_p2p_deg"] < 2.0).all()
        # what it moves is what holding the heading needs (linear estimate within 10 %)
        np.testing.assert_allclose(
            implicit["final_rudder_p2p_deg"], implicit["holding_rudder_p2p_deg"], rtol=0.1
        )
    # the limit-cycle part, beyond the holding need, shrinks by far more than 10x
    excess = "final_rudder_p2p_excess_deg"
    assert (np.abs(implicit[excess]) < 0.01 * explicit[excess]).all()
    assert (implicit["rudder_tv_deg"] < 0.1 * explicit["rudder_tv_deg"]).all()
