"""The CasADi plant and sliding derivation agree with the numpy simulator model."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from toolbox.config import Config
from toolbox.control.base import Measurement, NominalModel, Reference
from toolbox.control.sosmc import SuperTwisting
from toolbox.ops.symbolic import CASADI
from toolbox.plant.model import SwayYawModel, rhs
from toolbox.symbolic.lyapunov import lyapunov_derivative, phi_max
from toolbox.symbolic.model import derive_sliding


@pytest.fixture(scope="module")
def model() -> SwayYawModel:
    return SwayYawModel.from_settings(Config().plant)


def _plant_function(model: SwayYawModel) -> ca.Function:
    """``F(x, delta_c, d) -> x_dot``: :func:`toolbox.plant.model.rhs` on SX symbols."""
    x = [ca.SX.sym(n) for n in ("v", "r", "psi", "delta")]
    delta_c, d = ca.SX.sym("delta_c"), ca.SX.sym("d")
    x_dot = rhs(model, x, delta_c, d, CASADI)
    return ca.Function("plant", [ca.vertcat(*x), delta_c, d], [ca.vertcat(*x_dot)])


def _riccati_solution(k1: float, k2: float, Phi: float) -> np.ndarray:
    """A ``P > 0`` of ``A^T P + P A + P B B^T P + Phi^2 C^T C = 0`` (``Phi < Phi_max``):
    the stabilising solution, from the stable invariant subspace of the Hamiltonian."""
    A = np.array([[-0.5 * k1, 0.5], [-k2, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q = Phi**2 * np.array([[1.0, 0.0], [0.0, 0.0]])
    H = np.block([[A, B @ B.T], [-Q, -A.T]])
    _, Z, n_stable = scipy.linalg.schur(H, sort="lhp")
    assert n_stable == 2, f"no stabilising solution: Phi = {Phi} >= {phi_max(k1, k2)}"
    X1, X2 = Z[:2, :2], Z[2:, :2]
    P = np.real(np.linalg.solve(X1.T, X2.T)).T
    return 0.5 * (P + P.T)


def _random_states(rng: np.random.Generator, n: int, delta_max: float) -> np.ndarray:
    scale = np.array([0.3, 0.5, np.pi, delta_max])
    return (2.0 * rng.random((n, 4)) - 1.0) * scale


def test_casadi_plant_matches_numpy(model: SwayYawModel) -> None:
    rng = np.random.default_rng(1)
    x = _random_states(rng, 500, model.delta_max)
    delta_c = (2.0 * rng.random(500) - 1.0) * model.delta_max
    d = rng.normal(0.0, 0.1, 500)
    f = _plant_function(model).map(500)
    sym = np.asarray(f(x.T, delta_c[None], d[None])).T
    np.testing.assert_allclose(sym, model.derivatives(x, delta_c, d), rtol=0.0, atol=1e-12)


def test_x_dot_splits_into_a_plus_gamma_u_st(model: SwayYawModel) -> None:
    nominal = NominalModel.from_paper_form(model.paper_form, (0.9, 1.1, 1.2))
    der = derive_sliding(model, nominal)
    rng = np.random.default_rng(2)
    args = rng.normal(0.0, 0.2, (len(der.symbols), 50))
    s = list(der.symbols)
    args[s.index("kappa")] = 1.0 + 0.1 * rng.random(50)
    x_dot, a, gamma, u_st = (
        np.asarray(der.function(n).map(50)(*args)).ravel() for n in ("x_dot", "a", "gamma", "U_st")
    )
    np.testing.assert_allclose(x_dot, a + gamma * u_st, atol=1e-12)
    expected_gamma = args[s.index("kappa")] * model.paper_form.C3 * args[s.index("wt")]
    np.testing.assert_allclose(gamma, expected_gamma, rtol=1e-12)


def test_a_dot_matches_finite_difference_along_the_plant(model: SwayYawModel) -> None:
    nominal = NominalModel.from_paper_form(model.paper_form)
    der = derive_sliding(model, nominal)
    names = list(der.symbols)
    vals = dict.fromkeys(names, 0.0) | {"v": 0.05, "r": 0.1, "delta": 0.1, "d": 0.03}
    vals |= {"d_dot": 0.02, "kappa": 1.0, "lam": 0.5}
    a_fun, a_dot_fun = der.function("a"), der.function("a_dot")
    h = 1e-6
    x = np.array([[vals["v"], vals["r"], 0.0, vals["delta"]]])
    rates = model.derivatives(x, np.array([vals["delta"]]), vals["d"])[0]
    later = vals | {"v": vals["v"] + h * rates[0], "r": vals["r"] + h * rates[1]}
    later["d"] = vals["d"] + h * vals["d_dot"]
    fd = (float(a_fun(*later.values())) - float(a_fun(*vals.values()))) / h
    assert float(a_dot_fun(*vals.values())) == pytest.approx(fd, rel=1e-4)


@pytest.mark.parametrize("use_beta", [True, False])
def test_symbolic_u_eq_is_the_laws(model: SwayYawModel, use_beta: bool) -> None:
    """U_eq, U_st and x of the derivation equal the numpy law's at random points."""
    nominal = NominalModel.from_paper_form(model.paper_form, (0.9, 1.1, 1.2))
    der = derive_sliding(model, nominal, use_beta)
    rng = np.random.default_rng(4)
    n = 200
    names = list(der.symbols)
    args = rng.normal(0.0, 0.2, (len(names), n))
    law = SuperTwisting(nominal, model.delta_max, use_beta=use_beta)
    for g in law.gain_names:
        args[names.index(g)] = 0.1 + rng.random(n)
    col = dict(zip(names, args, strict=True))
    gains = np.stack([col[g] for g in law.gain_names], axis=1)
    meas = Measurement(col["e"], col["r"], col["v"] / model.speed)
    ref = Reference(0.0, col["psi_d_dot"], col["psi_d_ddot"])
    _, _, aux = law.step(gains, col["nu"][:, None], meas, ref)
    for name, key in (("U_eq", "u_eq"), ("U_st", "u_st"), ("x", "x")):
        sym = np.asarray(der.function(name).map(n)(*args)).ravel()
        np.testing.assert_allclose(sym, aux[key], rtol=1e-13, atol=1e-15, err_msg=name)
    e_dot = col["r"] - col["psi_d_dot"]
    beta_term = nominal.C2h * col["v"] / model.speed if use_beta else 0.0
    by_hand = col["psi_d_ddot"] - col["lam"] * e_dot - nominal.C1h * col["r"] - beta_term
    np.testing.assert_allclose(aux["u_eq"], by_hand / nominal.C3h, rtol=1e-12)


def test_lyapunov_derivative_negative_when_condition_holds() -> None:
    k1, k2, Phi = 4.0, 3.0, 2.0
    assert Phi < phi_max(k1, k2)
    P = _riccati_solution(k1, k2, 0.5 * (Phi + phi_max(k1, k2)))
    assert np.all(np.linalg.eigvalsh(P) > 0)
    s, _, V_dot = lyapunov_derivative()
    f = ca.Function("V_dot", list(s.values()), [V_dot]).map(2000)
    rng = np.random.default_rng(3)
    z = rng.normal(0.0, 1.0, (2, 2000))
    rho = Phi * (2.0 * rng.random(2000) - 1.0)
    p = np.repeat([[P[0, 0]], [P[0, 1]], [P[1, 1]], [k1], [k2]], 2000, axis=1)
    values = np.asarray(f(*z, *p, rho)).ravel()
    assert np.all(values < 0.0)
