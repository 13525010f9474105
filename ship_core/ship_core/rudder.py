"""A propeller with a rudder behind it: the MMG model's rudder force and its inflow.

The rudder makes force only with water flowing over it. Its model is the rudder of the MMG
standard method (H. Yasukawa and Y. Yoshimura, Introduction of MMG standard method for ship
maneuvering predictions, J. Mar. Sci. Technol. 20:37-52, 2015, its rudder forces; the same normal
force model as T. I. Fossen, Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd
ed., Wiley 2021, section 9.5.1; his ship model shipClarke83 of the Python Vehicle
Simulator uses it), written in REP-103 (x ahead, y to port, z up), with the
rudder angle delta > 0 turning the ship to port (its trailing edge to port):

    u_P = (1 - w_P) u                                     the propeller's advance speed
    u_R = epsilon sqrt(eta s^2 + (1 - eta) u_P^2),        eta = D_P / H_R
    s   = (1 - kappa) u_P + kappa sqrt(u_P^2 + 8 T / (rho pi D_P^2))    (T > 0; else s = u_P)
    v_R = -gamma_R (v + l_R r)                            the lateral inflow
    U_R^2 = u_R^2 + v_R^2,  alpha_R = delta - atan2(v_R, u_R)
    F_N = rho/2 A_R U_R^2 f_alpha sin(alpha_R)            the rudder's normal force
    X_R = -(1 - t_R) F_N sin(delta)
    Y_R = -(1 + a_H) F_N cos(delta)
    N_R = -(x_R + a_H x_H) F_N cos(delta) - y_R X_R

u, v, r are the ship's velocities through the water. s is the MMG paper's rudder inflow from
the actuator-disc momentum theory, 1 + kappa (sqrt(1 + 8 K_T / (pi J^2)) - 1) times u_P,
rewritten with the thrust T = rho n^2 D_P^4 K_T so that it holds at u_P = 0 (bollard: the race
alone, u_R = epsilon kappa sqrt(eta 8 T / (rho pi D_P^2))). At zero speed and zero thrust U_R
= 0 and the rudder makes no force. A propeller turning astern (T <= 0) makes no race over
the rudder; a ship going astern (u < 0) has a negative u_R and a reversed rudder force.
-y_R X_R is the yaw moment of the rudder's drag off the centre line (twin rudders); MMG's
single rudder has y_R = 0. The MMG paper's gamma_R takes one value for each sign of the
drift angle at the rudder; this model takes one (a file says which). The propeller's own
surge force is (1 - t_P) T (MMG's X_P).

:func:`angle_for` inverts the yaw moment for the rudder angle at a given inflow: with
c = -(x_R + a_H x_H) rho/2 A_R U_R^2 f_alpha and b = atan2(v_R, u_R),
N = c sin(delta - b) cos(delta) = c/2 (sin(2 delta - b) - sin b), so
delta = (asin(2 N / c + sin b) + b) / 2 (the asin's argument clipped to [-1, 1]), or the
other branch (pi - asin(...) + b) / 2 where that is the smaller angle modulo pi (water from
astern), clipped to the rudder's range. The standard library only (the foundation's rule).
"""

import math
from typing import NamedTuple


class Inflow(NamedTuple):
    """The water over one rudder."""

    u: float  # axial inflow speed u_R [m/s] (> 0: from ahead)
    v: float  # lateral inflow speed v_R [m/s] (> 0: towards port)
    speed_sq: float  # U_R^2 [m^2/s^2]
    gain: float  # c = -(x_R + a_H x_H) rho/2 A_R U_R^2 f_alpha [N m]: yaw moment per sin


def inflow(t, i: int, u: float, v: float, r: float, thrust: float) -> Inflow:
    """Return the inflow of rudder i of thrusters t at (u, v, r) through the water, thrust T."""
    u_p = (1.0 - t.wake_fraction[i]) * u
    eta = t.propeller_diameter[i] / t.rudder_span[i]
    if thrust > 0.0:
        d = t.propeller_diameter[i]
        s = (1.0 - t.race_factor[i]) * u_p + t.race_factor[i] * math.sqrt(
            u_p * u_p + 8.0 * thrust / (t.water_density * math.pi * d * d))
    else:
        s = u_p
    u_r = t.rudder_wake_ratio[i] * math.copysign(
        math.sqrt(eta * s * s + (1.0 - eta) * u_p * u_p), s)
    v_r = -t.straightening[i] * (v + t.rudder_inflow_lever[i] * r)
    speed_sq = u_r * u_r + v_r * v_r
    gain = -(t.x[i] + t.rudder_hull_factor[i] * t.rudder_hull_x[i]) * 0.5 * \
        t.water_density * t.rudder_area[i] * speed_sq * t.rudder_lift_slope[i]
    return Inflow(u_r, v_r, speed_sq, gain)


def normal_force(t, i: int, flow: Inflow, delta: float) -> float:
    """Return the normal force F_N [N] of rudder i at angle delta [rad] in the inflow."""
    if flow.speed_sq == 0.0:
        return 0.0
    alpha = delta - math.atan2(flow.v, flow.u)
    return 0.5 * t.water_density * t.rudder_area[i] * flow.speed_sq * \
        t.rudder_lift_slope[i] * math.sin(alpha)


def forces(t, i: int, flow: Inflow, delta: float, thrust: float) -> tuple:
    """Return (surge, sway, yaw) of propeller-and-rudder i: its thrust and its rudder's force."""
    f_n = normal_force(t, i, flow, delta)
    x_r = -(1.0 - t.rudder_drag_deduction[i]) * f_n * math.sin(delta)
    y_r = -(1.0 + t.rudder_hull_factor[i]) * f_n * math.cos(delta)
    n_r = -(t.x[i] + t.rudder_hull_factor[i] * t.rudder_hull_x[i]) * f_n * math.cos(delta)
    x_p = (1.0 - t.thrust_deduction[i]) * thrust
    return x_p + x_r, y_r, n_r - t.y[i] * (x_p + x_r)


def angle_for(t, i: int, flow: Inflow, moment: float, now: float = 0.0) -> float:
    """Return the rudder angle [rad] of rudder i that makes the yaw moment [N m] in the inflow.

    The inverse of the lift curve (module docstring), clipped to the rudder's range. Without
    inflow no angle makes a moment: the rudder keeps its angle ``now``.
    """
    lo, hi = t.angle_min[i], t.angle_max[i]
    if flow.gain == 0.0:
        return min(max(now, lo), hi)
    b = math.atan2(flow.v, flow.u)
    s = math.asin(min(max(2.0 * moment / flow.gain + math.sin(b), -1.0), 1.0))
    # the two branches of the asin, each modulo pi (delta + pi makes the same moment): the
    # smaller angle (with water from astern, b near pi, it is the second)
    delta = min((math.fmod(d + 2.5 * math.pi, math.pi) - 0.5 * math.pi
                 for d in (0.5 * (s + b), 0.5 * (math.pi - s + b))), key=abs)
    return min(max(delta, lo), hi)
