"""The twin hull: 3-DOF surge, sway and yaw with quadratic damping, two fixed propellers.

Body frame x forward, y to port, z up; the world frame x east, y north. State (x, y, psi,
u, v, r). With the thrusts T_p (port propeller, at y = +b) and T_s (starboard, at y = -b)::

    m11 du/dt = m22 v r - (d11 + d11q |u|) u + T_p + T_s
    m22 dv/dt = -m11 u r - (d22 + d22q |v|) v
    m33 dr/dt = (m11 - m22) u v - (d33 + d33q |r|) r + b (T_s - T_p)
    dx/dt = u cos psi - v sin psi,  dy/dt = u sin psi + v cos psi,  dpsi/dt = r

A wrench (X, N) becomes the two thrusts T_p = X/2 - N/(2b), T_s = X/2 + N/(2b), each clipped
to [-astern_max, ahead_max]. One period is integrated with ``substeps`` classical Runge-Kutta
steps, the thrusts held. Pure Python: the same inputs give the same bits on every run.
"""

from dataclasses import dataclass, field
import math


def _doc(default, text):
    return field(default=default, metadata={'doc': text})


@dataclass
class HullParams:
    """The hull and its propellers (the node's parameters of the same names)."""

    m11: float = _doc(200.0, 'surge inertia with added mass [kg]')
    m22: float = _doc(250.0, 'sway inertia with added mass [kg]')
    m33: float = _doc(80.0, 'yaw inertia with added mass [kg m^2]')
    d11: float = _doc(70.0, 'linear surge damping [kg/s]')
    d22: float = _doc(100.0, 'linear sway damping [kg/s]')
    d33: float = _doc(50.0, 'linear yaw damping [kg m^2/s]')
    d11q: float = _doc(20.0, 'quadratic surge damping [kg/m]')
    d22q: float = _doc(40.0, 'quadratic sway damping [kg/m]')
    d33q: float = _doc(10.0, 'quadratic yaw damping [kg m^2]')
    half_spacing: float = _doc(0.5, 'lateral offset b of each propeller from the centre line '
                               '[m]')
    ahead_max: float = _doc(100.0, 'largest thrust of one propeller, ahead [N]')
    astern_max: float = _doc(70.0, 'largest thrust of one propeller, astern [N]')

    def problems(self) -> list:
        """Return what is wrong with the values (empty when they can be used)."""
        out = [f'{name} must be a positive finite number, got {getattr(self, name)!r}'
               for name in ('m11', 'm22', 'm33', 'half_spacing')
               if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0)]
        out += [f'{name} must be finite and >= 0, got {getattr(self, name)!r}'
                for name in ('d11', 'd22', 'd33', 'd11q', 'd22q', 'd33q', 'ahead_max',
                             'astern_max')
                if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0)]
        return out


def thrusts(p: HullParams, force_x: float, torque_z: float) -> tuple:
    """Return (port, starboard) thrust [N] for a surge force [N] and yaw moment [N m]."""
    half, turn = 0.5 * force_x, 0.5 * torque_z / p.half_spacing
    return (min(p.ahead_max, max(-p.astern_max, half - turn)),
            min(p.ahead_max, max(-p.astern_max, half + turn)))


def derivative(p: HullParams, s: tuple, port: float, starboard: float) -> tuple:
    """Return d/dt of the state s = (x, y, psi, u, v, r) under the two thrusts."""
    _, _, psi, u, v, r = s
    c, sn = math.cos(psi), math.sin(psi)
    du = (p.m22 * v * r - (p.d11 + p.d11q * abs(u)) * u + port + starboard) / p.m11
    dv = (-p.m11 * u * r - (p.d22 + p.d22q * abs(v)) * v) / p.m22
    dr = ((p.m11 - p.m22) * u * v - (p.d33 + p.d33q * abs(r)) * r
          + p.half_spacing * (starboard - port)) / p.m33
    return (u * c - v * sn, u * sn + v * c, r, du, dv, dr)


def step(p: HullParams, s: tuple, port: float, starboard: float, dt: float,
         substeps: int = 1) -> tuple:
    """Return the state after dt [s], the thrusts held, by substeps RK4 steps."""
    h = dt / substeps
    for _ in range(substeps):
        k1 = derivative(p, s, port, starboard)
        k2 = derivative(p, tuple(a + 0.5 * h * b for a, b in zip(s, k1)), port, starboard)
        k3 = derivative(p, tuple(a + 0.5 * h * b for a, b in zip(s, k2)), port, starboard)
        k4 = derivative(p, tuple(a + h * b for a, b in zip(s, k3)), port, starboard)
        s = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                  for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))
    return s


def quaternion_z(psi: float) -> tuple:
    """Return the quaternion (x, y, z, w) of a rotation by psi about +z."""
    return 0.0, 0.0, math.sin(0.5 * psi), math.cos(0.5 * psi)
