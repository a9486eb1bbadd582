"""Frame conventions: quaternions to NED/FRD Euler angles, ENU/FLU to NED/FRD.

The toolbox works in NED world axes and FRD body axes (SPEC: x forward, y
starboard, z down). ROS's default (REP 103) is ENU world and FLU body axes.
With ``T_w`` the NED <- ENU axis swap and ``T_b = diag(1, -1, -1)`` (FRD <-> FLU),
an attitude ``R`` (body -> world) becomes ``T_w R T_b``; body vectors become
``T_b x``. Euler angles are zyx (roll phi, pitch theta, yaw psi) of the NED/FRD
rotation: ``R = Rz(psi) Ry(theta) Rx(phi)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toolbox.errors import ConfigError

Array = NDArray[np.float64]
#: NED <- ENU (swap x and y, flip z).
T_WORLD = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD <-> FLU.
T_BODY = np.diag([1.0, -1.0, -1.0])
#: Largest tolerated deviation of a quaternion's norm from 1.
NORM_TOLERANCE = 1e-3


def frames_from_ids(world_id: str, body_id: str) -> tuple[str, str]:
    """``(world, body)`` frames named by ROS frame ids (REP 105 suffixes).

    A world frame id ending in ``ned`` is NED, any other ENU (REP 103); a body
    frame id ending in ``frd`` is FRD, any other FLU.
    """
    world = "ned" if world_id.lower().endswith("ned") else "enu"
    body = "frd" if body_id.lower().endswith("frd") else "flu"
    return world, body


def rotation_matrices(q: Array, where: str) -> Array:
    """Rotation matrices of quaternions ``q`` (N, 4) in ROS order ``(x, y, z, w)``.

    Raises :class:`ConfigError` naming ``where`` for a quaternion whose norm is
    off 1 by more than :data:`NORM_TOLERANCE` (not a unit quaternion).
    """
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(~(np.abs(norm - 1.0) <= NORM_TOLERANCE))
    if bad.size:
        raise ConfigError(
            f"{where}: quaternion {int(bad[0])} has norm {norm[bad[0]]:.6g}, not 1 "
            "(is the field a quaternion in x, y, z, w order?)"
        )
    x, y, z, w = (q / norm[:, None]).T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def to_ned_frd(R: Array, world: str, body: str) -> Array:
    """Attitudes ``R`` (N, 3, 3), body -> world in the given frames, as NED/FRD."""
    out = R
    if world == "enu":
        out = T_WORLD @ out
    if body == "flu":
        out = out @ T_BODY
    return out


def euler_zyx(R: Array) -> tuple[Array, Array, Array]:
    """``(phi, theta, psi)`` (rad) of rotation matrices ``R`` (N, 3, 3), zyx convention."""
    psi = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    theta = -np.arcsin(np.clip(R[:, 2, 0], -1.0, 1.0))
    phi = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    return phi, theta, psi


def body_sign(body: str, axis: int) -> float:
    """Factor turning a body-axis component (0 x, 1 y, 2 z) of ``body`` into FRD."""
    return 1.0 if body == "frd" or axis == 0 else -1.0


def heading_to_ned(psi: Array, world: str) -> Array:
    """A heading angle of ``world`` (ENU yaw: from east, counter-clockwise) as NED heading."""
    return psi if world == "ned" else 0.5 * np.pi - psi
