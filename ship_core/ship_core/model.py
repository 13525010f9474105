"""The 3-DOF surface-ship model of the paper, eq. (1)-(4): the one place its equations live.

State: pose eta = (x, y, psi) in the odom frame and body velocities nu = (u, v, r); see
:mod:`ship_core.frames` for how these map onto ROS frames. Inputs: surge force tau_u [N] and
yaw moment tau_r [N m]; there is no sway actuator (underactuated).

    M nu_dot + C(nu) nu + D nu = tau,     tau = (tau_u, 0, tau_r)        (1), (3)
    eta_dot = J(psi) nu                                                  (1), (2)

with M = diag(m11, m22, m33), D = diag(d11, d22, d33) and C(nu) of (3). Written out, this is
eq. (4), which :func:`accelerations` and :func:`kinematics` implement:

    x_dot   = u cos(psi) - v sin(psi)
    y_dot   = u sin(psi) + v cos(psi)
    psi_dot = r
    u_dot   = ( m22 v r - d11 u + tau_u) / m11
    v_dot   = (-m11 u r - d22 v        ) / m22
    r_dot   = ((m11 - m22) u v - d33 r + tau_r) / m33

Deviations from the printed paper (checked: expanding C(nu) nu of (3) gives exactly (4)):

* (1) prints ``eta_dot = J(eta) tau``; the kinematics map velocities, ``eta_dot = J(eta) nu``.
* (1)-(2) print ``eta = [x, y, z]`` and ``J[2, 2] = 0``; the third coordinate is the heading
  psi and ``J[2, 2] = 1`` (otherwise psi_dot = 0, contradicting psi_dot = r in (4)).
"""

from dataclasses import dataclass

from ship_core.config import param, validate


@dataclass(frozen=True)
class ShipParams:
    """Inertia (rigid body plus added mass) and linear damping of the ship, eq. (3).

    Defaults are the paper's values (from Dong and Guo, 2005).
    """

    m11: float = param(200.0, 'surge inertia m11 (mass plus added mass)', 'kg', gt=0.0)
    m22: float = param(250.0, 'sway inertia m22 (mass plus added mass)', 'kg', gt=0.0)
    m33: float = param(80.0, 'yaw inertia m33 (moment of inertia plus added)', 'kg m^2', gt=0.0)
    d11: float = param(70.0, 'linear surge damping d11', 'kg/s', gt=0.0)
    d22: float = param(100.0, 'linear sway damping d22', 'kg/s', gt=0.0)
    d33: float = param(50.0, 'linear yaw damping d33', 'kg m^2/s', gt=0.0)

    def __post_init__(self):
        validate(self)


def accelerations(p: ShipParams, u: float, v: float, r: float,
                  tau_u: float, tau_r: float, f_v: float = 0.0) -> tuple:
    """Return (u_dot, v_dot, r_dot) of eq. (4) for body velocities (u, v, r) and inputs.

    f_v is an external sway force [N] (a disturbance; the ship has no sway actuator).
    """
    return ((p.m22 * v * r - p.d11 * u + tau_u) / p.m11,
            (-p.m11 * u * r - p.d22 * v + f_v) / p.m22,
            ((p.m11 - p.m22) * u * v - p.d33 * r + tau_r) / p.m33)


def inverse_dynamics(p: ShipParams, u: float, v: float, r: float,
                     u_dot: float, r_dot: float) -> tuple:
    """Return (tau_u, tau_r) that produce accelerations (u_dot, r_dot) at (u, v, r).

    The inverse of the first and third line of the dynamics of eq. (4). Along the reference
    this is the open-loop feedforward of eq. (20), corrected:

        tau_ur = m11 u_r_dot + d11 u_r - m22 v_r r_r                         (20), as printed
        tau_rr = m33 r_r_dot - (m11 - m22) u_r v_r + d33 r_r                 (20), corrected

    The paper prints ``tau_rr = m33 r_r_dot - (m11 - m22)/m33 r_r u_r + d33 r_r``: the
    Coriolis term is divided by m33 a second time and has r_r where v_r belongs. Both slips
    break the identity tau_rr = m33 r_dot - ((m11 - m22) u v - d33 r) of (4), which the
    open-loop replay test (test/test_core_planner.py) checks numerically.
    """
    return (p.m11 * u_dot + p.d11 * u - p.m22 * v * r,
            p.m33 * r_dot - (p.m11 - p.m22) * u * v + p.d33 * r)


def kinematics(cos_psi: float, sin_psi: float, u: float, v: float) -> tuple:
    """Return (x_dot, y_dot) = R(psi) (u, v) of eq. (4), given cos(psi) and sin(psi)."""
    return u * cos_psi - v * sin_psi, u * sin_psi + v * cos_psi
