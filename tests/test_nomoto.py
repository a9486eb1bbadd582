"""Nomoto parameters from python-control against an independent transfer function."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from toolbox.plant.model import SwayYawModel
from toolbox.plant.nomoto import linearise, plant_nlsys


def independent_nomoto(model: SwayYawModel) -> tuple[float, float, float, float]:
    """K, T1, T2, T3 of r/delta from the analytic A, B: num B1 s + (A10 B0 - A00 B1)."""
    A, B = model.linear_accelerations
    b1, b0 = B[1], A[1, 0] * B[0] - A[0, 0] * B[1]
    a1, a0 = -np.trace(A), np.linalg.det(A)
    poles = np.roots([1.0, a1, a0])
    T1, T2 = sorted((-1.0 / p).real for p in poles)[::-1]
    return b0 / a0, T1, T2, b1 / b0


def test_remus_nomoto_matches_independent_calculation(remus: SwayYawModel) -> None:
    lin = linearise(remus)
    K, T1, T2, T3 = independent_nomoto(remus)
    n = lin.nomoto
    for got, want in ((n.K, K), (n.T1, T1), (n.T2, T2), (n.T3, T3)):
        assert got == pytest.approx(want, rel=1e-5)
    assert pytest.approx(T1 + T2 - T3, rel=1e-5) == n.T
    assert n.T2 < 0, "negative T2: the Nomoto signature of the unstable pole"
    assert max(p.real for p in n.poles) > 0


def test_servo_adds_its_lag(remus: SwayYawModel) -> None:
    lin = linearise(remus)
    assert pytest.approx(lin.nomoto.T + remus.rudder_time_constant, rel=1e-6) == lin.nomoto_servo.T
    assert any(
        np.isclose(p.real, -1.0 / remus.rudder_time_constant) for p in lin.nomoto_servo.poles
    )


def test_stable_set_is_first_order(stable: SwayYawModel) -> None:
    n = linearise(stable).nomoto
    assert pytest.approx(0.82, rel=1e-6) == n.K
    assert pytest.approx(1.0, rel=1e-6) == n.T
    assert n.T2 == 0.0 and n.T3 == 0.0


def test_linearisation_matches_analytic_jacobian(remus: SwayYawModel) -> None:
    """Exact Jacobians: the linear model equals M^-1 A0, M^-1 B0 to rounding."""
    A, B = remus.linear_accelerations
    lin = linearise(remus)
    np.testing.assert_allclose(lin.hull.A[:2, :2], A, rtol=1e-13, atol=0)
    np.testing.assert_allclose(lin.hull.B[:2, 0], B, rtol=1e-13, atol=0)
    np.testing.assert_allclose(lin.with_servo.A[:2, :2], A, rtol=1e-13, atol=0)
    assert lin.with_servo.A[3, 3] == -1.0 / remus.rudder_time_constant
    assert lin.with_servo.B[3, 0] == 1.0 / remus.rudder_time_constant
    M_inv = remus.mass_inverse
    c = remus.coefficients
    np.testing.assert_allclose(lin.plant.B[:2, 1], M_inv[:, 1] * (c.Izz - c.Nrdot), rtol=1e-13)


def test_plant_nlsys_names_and_speed_parameter(remus: SwayYawModel) -> None:
    sys = plant_nlsys(remus)
    assert sys.state_labels == ["v", "r", "psi", "delta"]
    assert sys.input_labels == ["delta_c", "d"]
    assert sys.output_labels == ["v", "r", "psi", "delta"]
    x, u = np.array([0.05, -0.1, 0.3, 0.02]), np.array([0.1, 0.03])
    default = sys.dynamics(0.0, x, u)
    np.testing.assert_array_equal(default, remus.derivatives(x[None], u[:1], u[1])[0])
    faster = sys.dynamics(0.0, x, u, params={"U": 2.0})
    expected = replace(remus, speed=2.0).derivatives(x[None], u[:1], u[1])[0]
    np.testing.assert_array_equal(faster, expected)
    assert not np.allclose(faster[:2], default[:2])
