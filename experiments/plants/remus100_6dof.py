"""An independent 6-DOF model of a REMUS 100-class AUV, for ``sosmc validate``.

Written in plain numpy from published equations and coefficients, with its own
integrator and fin servo; it imports nothing from the toolbox (only the
protocol's shape is shared: ``reset``, ``advance``, ``output``,
``set_disturbance``, ``set_current``, see ``docs/validation.md``)::

    sosmc validate --plant experiments/plants/remus100_6dof.py:make_plant --profile engineering

Model (SNAME notation, body axes x forward, y starboard, z down; NED world)::

    M nu_r_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)
        = tau_fins + tau_prop + tau_crossflow + tau_axial + tau_d
    eta_dot = J(eta) nu,            nu_r = nu - nu_c

- Hull and mass: a prolate spheroid of length 1.6 m and diameter 0.19 m, neutrally
  buoyant, centre of gravity 2 cm below the centre of buoyancy; rigid-body inertia
  of a solid spheroid (Fossen 2021, Handbook of Marine Craft Hydrodynamics and
  Motion Control, 2nd ed., Wiley, sections 3.3 and 8.4.2).
- Added mass: Lamb's k-factors of a prolate spheroid (Lamb 1932, Hydrodynamics,
  section 373; Imlay 1961, DTMB report 1528), roll added inertia 0.3 Ix (Fossen
  2021, 8.4.2). The added-mass Coriolis matrix C_A is the Kirchhoff one with the
  surge-coupling terms of sway, heave, pitch and yaw (the Munk moments) dropped,
  as Fossen (2021, 8.4.2) does for this vehicle: on a real hull flow separation
  destroys most of them.
- Damping: axial drag ``0.5 rho Cd pi b^2 |u_r| u_r`` with Cd = 0.42 (Allen,
  Vorus and Prestero 2000, OCEANS, "Propulsion system performance enhancements on
  REMUS AUVs"); cross-flow drag by strip theory over the hull with the 2-D drag
  coefficient of a circular cylinder at sub-critical Reynolds number, 1.2 (Hoerner
  1965, Fluid-Dynamic Drag, ch. 3), integrated by 16-point Gauss-Legendre
  quadrature; low-speed linear damping by time constants (surge and sway 20 s,
  fading as exp(-3 U_r); yaw 1 s; roll and pitch relative damping 0.3 and 0.8),
  as in Fossen (2021, 8.4.2).
- Fins: the rudder's side force ``Y = -0.5 rho U_h^2 A_r CL_delta delta`` at
  x = -L/2, with A_r = 2 x 0.00665 m^2 and CL_delta = 0.5 (Fossen 2021, 8.4.2),
  and its induced drag in surge; the stern planes are held at 0.
- Propeller: thrust ``rho D_p^4 KT(J) |n| n`` with a linear open-water curve
  KT(J) = 0.4566 - 0.4172 J/0.6632 of a Wageningen B3-72 screw of 0.14 m,
  advance speed 0.944 U, thrust deduction 0.1 (Allen et al. 2000; Fossen 2021);
  the rpm is trimmed at each :meth:`Remus100.reset` to hold the requested surge
  speed straight ahead; the propeller torque's roll moment is left out.
- Fin servo (ours: no published figures for the REMUS fin actuator): first order,
  ``delta_dot = clip((sat(delta_c) - delta) / T_s, -rate_max, rate_max)``,
  T_s = 0.1 s, 20 deg/s, +-15 deg.
- Disturbance: a yaw acceleration ``d(t)`` (rad/s^2) enters as the yaw moment
  ``M[5, 5] d(t)``, M[5, 5] the yaw inertia with added inertia. Current: constant
  in NED, ``nu_c = R^T [V_c cos beta_c, V_c sin beta_c, 0]``.
- Integration: classical RK4 with at most 10 ms sub-steps per ``advance``.

The heading it reports is wrapped to [-pi, pi), as a compass gives it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

RHO, G = 1026.0, 9.81
#: 16-point Gauss-Legendre nodes and weights on [-1, 1] (cross-flow strips).
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(16)


def _skew(a: np.ndarray) -> np.ndarray:
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (numpy.cross costs ten times more on vectors this small)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R(body -> NED), zyx Euler angles."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta),
                              math.sin(theta), math.cos(psi), math.sin(psi))  # fmt: skip
    return np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])  # fmt: skip


def _euler_rates(phi: float, theta: float) -> np.ndarray:
    """T(phi, theta): Euler angle rates from body rates (theta away from +-90 deg)."""
    cf, sf, ct, tt = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def _lamb_factors(a: float, b: float) -> tuple[float, float, float]:
    """Lamb's added-mass factors (k1 axial, k2 lateral, k' rotational) of a prolate spheroid."""
    e = math.sqrt(1.0 - (b / a) ** 2)
    log = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e**2) / e**3 * (0.5 * log - e)
    beta0 = 1.0 / e**2 - (1.0 - e**2) / (2.0 * e**3) * log
    k1, k2 = alpha0 / (2.0 - alpha0), beta0 / (2.0 - beta0)
    kr = e**4 * (beta0 - alpha0) / ((2.0 - e**2) * (2.0 * e**2 - (2.0 - e**2) * (beta0 - alpha0)))
    return k1, k2, kr


class Remus100:
    """A REMUS 100-class AUV in 6 DOF with its rudder servo (module docstring).

    Parameters
    ----------
    servo_time_constant : float
        Fin servo time constant T_s, s.
    rate_max_deg_s, delta_max_deg : float
        Fin rate (deg/s) and position (deg) limits.
    crossflow_cd : float
        2-D cross-flow drag coefficient of the hull sections.
    max_step : float
        Longest RK4 sub-step, s.
    """

    name = "remus100-6dof"

    def __init__(
        self,
        servo_time_constant: float = 0.1,
        rate_max_deg_s: float = 20.0,
        delta_max_deg: float = 15.0,
        crossflow_cd: float = 1.2,
        max_step: float = 0.01,
    ) -> None:
        self.length, self.diameter = 1.6, 0.19
        a, b = self.length / 2.0, self.diameter / 2.0
        self.a, self.b = a, b
        self.m = RHO * 4.0 / 3.0 * math.pi * a * b**2
        self.r_g = np.array([0.0, 0.0, 0.02])
        self.weight = self.m * G
        inertia_cg = np.diag([0.4 * self.m * b**2, *(2 * [0.2 * self.m * (a**2 + b**2)])])
        s_g = _skew(self.r_g)
        self.inertia_co = inertia_cg - self.m * s_g @ s_g
        m_rb = np.block([[self.m * np.eye(3), -self.m * s_g], [self.m * s_g, self.inertia_co]])
        k1, k2, kr = _lamb_factors(a, b)
        ix, iy = inertia_cg[0, 0], inertia_cg[1, 1]
        self.added = np.array([k1 * self.m, k2 * self.m, k2 * self.m, 0.3 * ix, kr * iy, kr * iy])
        self.mass = m_rb + np.diag(self.added)
        self.mass_inv = np.linalg.inv(self.mass)
        self._linear_damping()
        self.rudder_area, self.cl_delta, self.x_rudder = 2 * 0.00665, 0.5, -a
        self.drag_cd = 0.42
        self.crossflow_cd = crossflow_cd
        self.prop_d, self.kt0, self.kt_slope = 0.14, 0.4566, (0.1798 - 0.4566) / 0.6632
        self.wake, self.deduction = 0.944, 0.1
        self.rudder_time_constant = servo_time_constant
        self.rate_max = math.radians(rate_max_deg_s)
        self.delta_max = math.radians(delta_max_deg)
        self.max_step = max_step
        self._d: Callable[[float], float] | None = None
        self._current = (0.0, 0.0)
        self.reset_to(1.5)

    def _linear_damping(self) -> None:
        """Diagonal low-speed linear damping from time constants and relative damping."""
        mdiag = np.diag(self.mass)
        zg_w = self.r_g[2] * self.weight
        w_roll, w_pitch = math.sqrt(zg_w / mdiag[3]), math.sqrt(zg_w / mdiag[4])
        self.damping = np.array([
            mdiag[0] / 20.0, mdiag[1] / 20.0, mdiag[2] / 20.0,
            mdiag[3] * 2 * 0.3 * w_roll, mdiag[4] * 2 * 0.8 * w_pitch, mdiag[5] / 1.0,
        ])  # fmt: skip

    # ---------------------------------------------------------------- protocol
    def reset(self, start: Any) -> None:
        """State of ``start`` (attributes u, v, r, psi, delta), at depth 0, level, time 0."""
        self.reset_to(
            start.u, getattr(start, "v", 0.0), getattr(start, "r", 0.0),
            getattr(start, "psi", 0.0), getattr(start, "delta", 0.0),
        )  # fmt: skip

    def reset_to(
        self, u: float, v: float = 0.0, r: float = 0.0, psi: float = 0.0, delta: float = 0.0
    ) -> None:
        """Trim the propeller for straight running at ``u`` (m/s) and set the state."""
        self.rps = self._trim_rps(u)
        x = np.zeros(14)
        x[0], x[1], x[5], x[11], x[12] = u, v, r, psi, delta
        self.x, self.t = x, 0.0
        self._d = None
        self._current = (0.0, 0.0)

    def set_disturbance(self, d: Callable[[float], float]) -> None:
        """Yaw acceleration d(t), rad/s^2 (time since reset, s)."""
        self._d = d

    def set_current(self, speed: float, direction: float) -> None:
        """Current of ``speed`` m/s flowing towards ``direction`` rad (NED)."""
        self._current = (float(speed), float(direction))

    def advance(self, dt: float, delta_c: float) -> None:
        """Integrate ``dt`` seconds, fin command ``delta_c`` (rad) held; RK4 sub-steps."""
        n = max(1, math.ceil(dt / self.max_step - 1e-9))
        h, t0 = dt / n, self.t
        for i in range(n):
            self.x = self._rk4(self.x, t0 + i * h, h, delta_c)
        self.t = t0 + dt

    def output(self) -> dict[str, float]:
        """Heading (wrapped), yaw rate, surge and sway velocity, fin angle."""
        x = self.x
        psi = (x[11] + math.pi) % (2.0 * math.pi) - math.pi
        return {"psi": psi, "r": x[5], "u": x[0], "v": x[1], "delta": x[12]}

    # ---------------------------------------------------------------- dynamics
    def _rk4(self, x: np.ndarray, t: float, h: float, delta_c: float) -> np.ndarray:
        k1 = self.derivatives(x, t, delta_c)
        k2 = self.derivatives(x + 0.5 * h * k1, t + 0.5 * h, delta_c)
        k3 = self.derivatives(x + 0.5 * h * k2, t + 0.5 * h, delta_c)
        k4 = self.derivatives(x + h * k3, t + h, delta_c)
        return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def derivatives(self, x: np.ndarray, t: float, delta_c: float) -> np.ndarray:
        """x = [u v w p q r | north east down phi theta psi | delta_r delta_s]."""
        nu, eta, delta = x[:6], x[6:12], float(x[12])
        R = _rotation(*eta[3:6])
        speed, direction = self._current
        nu_c = np.zeros(6)
        if speed:
            flow = np.array([speed * math.cos(direction), speed * math.sin(direction), 0.0])
            nu_c[:3] = R.T @ flow
        nu_r = nu - nu_c
        tau = self._forces(nu_r, delta)
        if self._d is not None:
            tau[5] += self.mass[5, 5] * self._d(t)
        coriolis = self._coriolis_rb(nu) + self._coriolis_added(nu_r)
        damping = self.damping.copy()
        damping[:2] *= math.exp(-3.0 * float(np.linalg.norm(nu_r[:3])))
        nu_c_dot = np.zeros(6)
        nu_c_dot[:3] = -_cross(nu[3:], nu_c[:3])
        rhs = tau - coriolis - damping * nu_r - self._restoring(eta)
        sat = min(max(delta_c, -self.delta_max), self.delta_max)
        rate = min(max((sat - delta) / self.rudder_time_constant, -self.rate_max), self.rate_max)
        out = np.empty(14)
        out[:6] = nu_c_dot + self.mass_inv @ rhs
        out[6:9] = R @ nu[:3]
        out[9:12] = _euler_rates(eta[3], eta[4]) @ nu[3:]
        out[12], out[13] = rate, 0.0
        return out

    def _coriolis_rb(self, nu: np.ndarray) -> np.ndarray:
        """C_RB(nu) nu in Kirchhoff's form: ``[w x p1, w x p2 + v x p1]`` with the
        momenta ``p1 = m (v + w x r_g)``, ``p2 = m r_g x v + I_o w``."""
        v, w = nu[:3], nu[3:]
        p1 = self.m * (v + _cross(w, self.r_g))
        p2 = self.m * _cross(self.r_g, v) + self.inertia_co @ w
        out = np.empty(6)
        out[:3] = _cross(w, p1)
        out[3:] = _cross(w, p2) + _cross(v, p1)
        return out

    def _coriolis_added(self, nu_r: np.ndarray) -> np.ndarray:
        """C_A(nu_r) nu_r of the diagonal added mass A without the surge couplings of
        sway, heave, pitch and yaw (the Munk terms; module docstring)::

            [0, -A33 w p, A22 v p, (A33 - A22) v w + (A66 - A55) q r,
             (A44 - A66) p r, (A55 - A44) p q]
        """
        _, v, w, p, q, r = nu_r
        _, a22, a33, a44, a55, a66 = self.added
        return np.array([
            0.0, -a33 * w * p, a22 * v * p,
            (a33 - a22) * v * w + (a66 - a55) * q * r, (a44 - a66) * p * r, (a55 - a44) * p * q,
        ])  # fmt: skip

    def _restoring(self, eta: np.ndarray) -> np.ndarray:
        """g(eta) of a neutrally buoyant hull with the centre of gravity z_g below."""
        phi, theta = eta[3], eta[4]
        zw = self.r_g[2] * self.weight
        return np.array([0, 0, 0, zw * math.cos(theta) * math.sin(phi), zw * math.sin(theta), 0])

    def _forces(self, nu_r: np.ndarray, delta: float) -> np.ndarray:
        """Fins, propeller, axial and cross-flow drag, in body axes."""
        u, v, w, _, q, r = nu_r
        tau = np.zeros(6)
        lift = 0.5 * RHO * (u * u + v * v) * self.rudder_area * self.cl_delta
        tau[0] -= lift * delta**2  # the rudder's drag
        tau[1] -= lift * delta
        tau[5] -= self.x_rudder * lift * delta
        tau[0] += (1.0 - self.deduction) * self._thrust(math.sqrt(u * u + v * v + w * w))
        tau[0] -= 0.5 * RHO * self.drag_cd * math.pi * self.b**2 * abs(u) * u
        x = self.a * _NODES
        vy, vz = v + x * r, w - x * q
        k = 0.5 * RHO * self.crossflow_cd * self.diameter * self.a * _WEIGHTS
        fy, fz = -k * np.abs(vy) * vy, -k * np.abs(vz) * vz
        tau[1] += fy.sum()
        tau[2] += fz.sum()
        tau[4] -= (x * fz).sum()
        tau[5] += (x * fy).sum()
        return tau

    def _thrust(self, speed: float) -> float:
        """Propeller thrust at ``self.rps`` and advance speed ``0.944 speed``, N."""
        n, d = self.rps, self.prop_d
        va = self.wake * speed
        return RHO * d**4 * (self.kt0 * abs(n) * n + self.kt_slope * (va / d) * abs(n))

    def _trim_rps(self, u: float) -> float:
        """Propeller speed (rev/s) whose net thrust balances the drag straight ahead at ``u``."""
        drag = 0.5 * RHO * self.drag_cd * math.pi * self.b**2 * u * u
        drag += self.damping[0] * math.exp(-3.0 * u) * u
        d = self.prop_d
        a = (1.0 - self.deduction) * RHO * d**4 * self.kt0
        b = (1.0 - self.deduction) * RHO * d**4 * self.kt_slope * self.wake * u / d
        return (-b + math.sqrt(b * b + 4.0 * a * drag)) / (2.0 * a)


def make_plant() -> Remus100:
    """The plant ``sosmc validate --plant ...:make_plant`` builds (default settings)."""
    return Remus100()
