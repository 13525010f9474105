"""Robust tracking law: the paper's backstepping in water-relative velocities, with estimates.

The paper's law (:mod:`ship_controller.backstepping`) assumes calm water. In a current V_c the
ship moves over ground with nu but through the water with nu_rho = nu - (R^T V_c, 0), and the
model (4) holds for nu_rho, not for nu (Fossen 2011, property 10.1, for an irrotational
constant current). An underactuated ship must therefore crab: hold a heading off the path's
tangent so that its sway through the water stays what its unactuated sway equation allows.
This law keeps the paper's error states, gains and derivation, and changes three things.

1. Estimator (from the measured odometry only)
----------------------------------------------
The odometry gives the velocity over ground, so the kinematics residual
eta' - R(psi) nu is zero: the current cannot be seen in the kinematics, only in the dynamics.
With a constant current V = (V_x, V_y) (odom) and constant body forces b = (b_u, b_v, b_r), the
model over ground is

    M nu' = tau + g(nu, psi; V) + b,
    g     = f(nu_rho) + M (r v_c, -r u_c, 0),   (u_c, v_c) = R(psi)^T V,  nu_rho = nu - nu_c,
    f(nu) = (m22 v r - d11 u, -m11 u r - d22 v, (m11 - m22) u v - d33 r)     (eq. (4))

Force observer (momentum form, no differentiation of the noisy velocity): b_hat' =
L (M nu' - tau - g(nu, psi; V_hat) - b_hat), integrated exactly over a control period h as

    b_hat_k = b_hat_k-1 + L (M (nu_k - nu_k-1) - h (tau_k-1 + (g_k-1 + g_k) / 2 + b_hat_k-1))

(tau_k-1 the command the controller sent, after its limits; g by the trapezoidal rule). Its
error obeys b_tilde' = -L b_tilde + (rate of the true b) + (force of the current error): a
first-order filter of bandwidth L (gain ``observer_gain`` in surge and sway,
``observer_gain_r`` in yaw; L h < 1 is required).

Current estimate. In surge and sway a current error V_tilde shows up as the force
A(r) R^T V_tilde with A(r) = [[d11, (m11 - m22) r], [(m11 - m22) r, d22]] (expand g). Every
period a share L_V h of the surge/sway force estimate is moved into the current estimate:

    V_hat_k = V_hat_k-1 + h L_V R(psi) A(r)^-1 (b_hat_u, b_hat_v),
    (b_hat_u, b_hat_v) <- (1 - h L_V) (b_hat_u, b_hat_v)

(the transfer keeps the total force the observer explains unchanged; L_V is
``current_gain``). At a fixed point b_hat_u = b_hat_v = 0: the surge/sway force is explained
by an *equivalent current*. Over ground, a cross-current and a constant sway force need the
same crab angle in steady straight motion (both give the ground sway velocity d_v / d22,
d_v = d22 v_c + b_v), so this attribution is exact for a pure current and right to first
order for a force; b_hat_r keeps the yaw moment (including the Munk moment of the current
error). |V_hat| is clamped to ``current_max``.

2. Crab reference (water-relative feedforward) and guidance
----------------------------------------------------------
From the planner's reference (x_r, y_r, psi_r, u_r, v_r, r_r, du, dv, dr): the path velocity
P1 = R(psi_r) (u_r, v_r), acceleration P2 = R(psi_r) (du - r_r v_r, dv + r_r u_r), course
beta = atan2(P1), beta' = (P1 x P2) / |P1|^2 and the planner's sideslip
gamma_r = atan2(v_r, u_r) (psi_r = beta - gamma_r). The reference ship must move along the
path *through the water* with W = P1 - V_hat (V_hat treated as constant: W' = P2), with its
own sway dynamics. Its course theta and sideslip gamma are kept as offsets from the planner's
(two states d_theta, d_gamma, so that with V_hat = 0 and no guidance the crab reference *is*
the planner's):

    theta = beta + d_theta,  gamma = gamma_r + d_gamma,  w = |W|,  n = max(w^2, eps^2),
    W_d   = W - kappa_g X_e - iota                          (guidance, see below)
    theta' = sat_B((W x P2) / n + sat_P(k_theta min(1, w^2/eps^2, |W_d|^2/eps^2)
                                        wrap(atan2(W_d) - theta)))
    gamma' = [(d22 + m22 rho) sin(gamma) + m11 theta' cos(gamma)] / ((m11 - m22) cos(gamma)),
    rho    = max((W . P2) / n, -d22 / (2 m22))              (rho = w'/w where not clamped)
    d_theta' = theta' - beta',  d_gamma' = gamma' - (beta' - r_r)

    psi_c = theta - gamma,  u_w = w cos(gamma),  v_w = w sin(gamma),  r_c = theta' - gamma',
    w' = w rho,  du_w = w' cos(gamma) - w sin(gamma) gamma',
    dv_w = w' sin(gamma) + w cos(gamma) gamma'.

gamma' is the planner's sideslip ODE (planner.py) divided by w, for a reference whose water
velocity has speed w and course theta; so m22 dv_w + d22 v_w + m11 u_w r_c = 0 holds exactly
(tested) wherever rho = w'/w. (W x P2)/w^2 is the exact course rate of W: without guidance
and with w >= eps, theta = atan2(W) is the paper's feasible reference for the path as seen
from the water, and the ship crabs by psi_c - beta + gamma.

Guidance (the cross-track correction). The paper's law corrects a cross-track error only
through the unactuated sway: alpha_v = -kappa (R^T X_e)_2 enters the heading as
mu u z_v, a lateral convergence rate of about mu u^2 kappa (0.003 1/s at u = 0.3 m/s).
Measured: with perfect current estimates but no guidance, a 0.1 m/s current leaves up to
0.44 m of periodic error on the paper's path, and a larger weight of z_v in V3 destabilises
the loop. So the crab course is pulled (rate k_theta, ``course_gain``) towards the course of
W_d, the water velocity that also closes the position error (``guidance_gain`` kappa_g), as
in LOS guidance: then the reference itself moves towards the path, lambda = R U_w - W below
is the correction. The pull is bounded (sat_P, ``pull_max``), the course rate too (sat_B,
B = min(``course_rate_max``, d22 tan(GAMMA_MAX - 0.1) / (2 m11)), so that the sideslip
equilibrium tan(gamma) = -m11 theta' / (d22 + m22 rho) stays below GAMMA_MAX), and rho is
clamped where the relative speed shrinks so fast that the sideslip dynamics would turn
unstable (the planner's check_feasible condition d22 + m22 w'/w > 0). Where the current nearly
cancels the path velocity (w < eps, ``min_water_speed``) the course of W is undefined; the
course rate is then limited (n = eps^2) and the pull fades out: the reference heading holds,
and its sway equation holds only approximately. If the current is faster than the path, W
points against the path and the reference heads into the current. The offsets are integrated
with the control period (explicit Euler; the sideslip dynamics are stable with rate at least
d22 / (2 (m22 - m11)) = 1 1/s, so h = 0.02 s is ample).

The yaw acceleration of the crab reference needs the third derivative of the path, which a
Reference sample does not carry: dr_c = dr + (backward difference of r_ff - r_r over the last
period), r_ff the r_c without the pull (smooth: it does not contain the measured X_e). This
is the only derivative not computed exactly; it enters only the feedforward of tau_r.

3. The law: the paper's, on water-relative velocities
-----------------------------------------------------
With nu_rho = (u - u_c_hat, v - v_c_hat, r), X_e = (x - x_r, y - y_r), psi_e = wrap(psi - psi_c),
U_e = (u_rho - u_w, v_rho - v_w), r_e = r - r_c:

    X_e'    = R U_e + lambda,  lambda = R U_w - W            (exact for V = V_hat constant)
    alpha   = -kappa R^T X_e
    alpha_u' = -kappa u_e - kappa (R^T lambda)_1 + r alpha_v
    alpha_v' = -kappa v_e - kappa (R^T lambda)_2 - r alpha_u
    z_u, z_v = U_e - alpha,   f_u = mu z_v r_c - c4 z_u z_v^2
    tau_1   = alpha_u' - c1 z_u - (R^T X_e)_1 + f_u
    tau_u   = m11 (tau_1 + du_w) - m22 v_rho r + d11 u_rho - b_hat_u
    delta_v = -mu alpha_u r_c - (d22/m22) v_e - dv_w - mu u_w r_c - (d22/m22) v_w
              + b_hat_v / m22 - alpha_v'
    sigma   = psi_e - q mu u_rho z_v,  alpha_r = -c_r sigma,  z_r = r_e - alpha_r
    z_v'    = -mu u_rho r_e - mu z_u r_c + delta_v
    alpha_r' = -c_r (r_e - q mu (u_rho' z_v + u_rho z_v'))
    tau_3   = alpha_r' - sigma - c z_r
    tau_r   = m33 (tau_3 + dr_c) - (m11 - m22) u_rho v_rho + d33 r - b_hat_r

with u_rho' = (m22 v_rho r - d11 u_rho + tau_u (after limits) + b_hat_u) / m11 from the
water-relative model and q = ``kv`` the weight of z_v in V3 = V2 + (q z_v^2 + psi_e^2) / 2
(the paper: q = 1, the default). These are the formulas of backstepping.py with
(u, v) -> nu_rho, the reference -> the crab reference and the bias forces added to the
inverse dynamics; with V_hat = 0, b_hat = 0 and kappa_g = 0 they are the paper's exact law
term by term (tested). lambda is computed as R U_w - W, which is the paper's
(R - R_r) U_r when the crab reference is the planner's, and stays exact when the guidance
turns theta away from atan2(W). Every derivative of the virtual controls is exact (tested
against finite differences along a closed loop in current and constant forces). Diagnostics
carry these error states and V4 of (49) (:func:`ship_controller.backstepping.lyapunov_v4`)
on the crab errors.

Integral action and anti-windup. The force observer is the integral action of the actuated
channels (b_hat integrates the momentum residual, so a constant force or current leaves no
standing error: tested), and the current estimate that of the crab. An integral of the
position error is available as well: iota' = k_i X_e (odom), entering the guidance W_d (an
integral LOS, Borhaug, Pavlov and Pettersen 2008), integrated only while |X_e| <
``integral_radius`` and the last command was not saturated by the actuator limits
(conditional integration), |iota| clamped to ``integral_max``; the force observer uses the
command after the limits, so it does not wind up either. Its default gain k_i is 0: measured
on the paper's path, with a steady 0.1 m/s current and +-20 % mismatch the remaining errors
are periodic (0.1 to 1.3 cm) and k_i = 2e-4 1/s^2 raises them (to 0.2 to 1.8 cm), the
campaign's median too (0.017 m to 0.019 m for 20 runs): the estimator already removes every
constant offset, and an integral cannot remove a periodic error.

What is and is not proven
-------------------------
* If V_hat = V and b_hat = b are exact and constant (a constant current, a constant yaw
  moment, b_u = b_v = 0), kappa_g = 0, w >= eps and theta = atan2(W), the closed loop in
  (X_e, z_u, z_v, psi_e, z_r) is the paper's closed loop (38)/(48) in water-relative
  variables, and the paper's ultimate boundedness argument, with the errata fixed as in
  backstepping.py, carries over unchanged (ultimate boundedness, not asymptotic stability).
* Not proven: the guidance term (kappa_g > 0, which the measurements need): it makes lambda
  a designed correction rather than a perturbation bounded by psi_e, and no Lyapunov function
  for the combination with the backstepping is claimed (integral LOS has proofs for straight
  paths, Caharija et al. 2016, not for this loop); the stability of the observer and the law
  together (no separation principle holds for this nonlinear loop; the observer is a
  first-order filter whose error is an input to the loop); the convergence of the current
  estimate when body-fixed forces and a current act together while the ship turns (the
  attribution is then approximate); behaviour while w < eps or a bound is active (the
  reference is then not feasible), under saturation, and for time-varying currents, wind and
  model mismatch. These are measured instead: the robustness campaign with the robust law.

The law is deterministic: its state (the estimates, the integral, the crab offsets and the
previous sample) advances only in :meth:`RobustController.compute`, by the elapsed reference
time (or the control period dt given at construction when that is not usable), and a call
that raises leaves it unchanged.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from ship_controller.backstepping import (Command, Diagnostics, lyapunov_v4, Outcome,
                                          safe)
from ship_core.config import ConfigError, param, validate
from ship_core.frames import wrap_angle
from ship_core.limits import ActuatorLimits
from ship_core.model import ShipParams

#: Largest sideslip |gamma| of the crab reference [rad] (its ODE divides by cos(gamma)).
GAMMA_MAX = 1.2
#: A period longer than this many control periods since the last sample is not trusted.
MAX_GAP_PERIODS = 10.0


@dataclass(frozen=True)
class RobustGains:
    """Gains of the robust law: the paper's six, the integral, the estimator, the crab."""

    k: float = param(0.03, 'position gain k (K = k I)', '1/s', gt=0.0)
    k1: float = param(0.01, 'position gain k1 (K1 = k1 I)', '1/s', ge=0.0)
    c1: float = param(10.0, 'surge error gain c1', '1/s', gt=0.0)
    cr: float = param(3.0, 'heading gain c_r', '1/s', gt=0.0)
    c: float = param(10.0, 'yaw-rate error gain c', '1/s', gt=0.0)
    c4: float = param(1.0, 'cross-term gain c4 of f_u (52)', 's/m^2', ge=0.0)
    kv: float = param(1.0, 'weight q of z_v in V3 = V2 + (q z_v^2 + psi_e^2) / 2 (the paper: '
                      '1); the heading answers a sway error by q mu u z_v', gt=0.0)
    ki: float = param(0.0, 'integral gain k_i of the position error (d iota / dt = k_i X_e)',
                      '1/s^2', ge=0.0)
    integral_radius: float = param(0.5, 'integrate only while the position error is below',
                                   'm', gt=0.0)
    integral_max: float = param(0.2, 'largest magnitude of the integral term iota', 'm/s',
                                ge=0.0)
    observer_gain: float = param(3.0, 'bandwidth L of the surge and sway force observer',
                                 '1/s', ge=0.0)
    observer_gain_r: float = param(1.0, 'bandwidth L of the yaw moment observer', '1/s',
                                   ge=0.0)
    current_gain: float = param(0.5, 'rate L_V at which force estimates become the current '
                                'estimate', '1/s', ge=0.0)
    current_max: float = param(2.0, 'largest magnitude of the current estimate', 'm/s',
                               ge=0.0)
    course_gain: float = param(1.0, 'pull k_theta of the crab course towards that of the '
                               'water-relative path velocity', '1/s', ge=0.0)
    pull_max: float = param(1.0, 'largest rate at which the crab course turns towards the '
                            'guidance course', 'rad/s', gt=0.0)
    course_rate_max: float = param(0.5, 'largest course rate of the crab reference (keeps its '
                                   'sideslip below GAMMA_MAX)', 'rad/s', gt=0.0)
    guidance_gain: float = param(0.05, 'kappa_g: the crab course steers towards the path, '
                                 'W_d = W - kappa_g X_e - iota', '1/s', ge=0.0)
    min_water_speed: float = param(0.02, 'eps: below this water-relative path speed the crab '
                                   'course rate is limited', 'm/s', gt=0.0)

    def __post_init__(self):
        validate(self)


class EstimatorState(NamedTuple):
    """Every state the law keeps between control steps (what a node should publish)."""

    current_x: float  # current estimate V_hat along odom +x [m/s]
    current_y: float  # current estimate V_hat along odom +y [m/s]
    bias_u: float  # surge force estimate b_hat_u [N] (not yet explained by the current)
    bias_v: float  # sway force estimate b_hat_v [N]
    bias_r: float  # yaw moment estimate b_hat_r [N m]
    integral_x: float  # integral term iota along odom +x [m/s]
    integral_y: float  # integral term iota along odom +y [m/s]
    course_offset: float  # d_theta: crab course minus the path's course [rad]
    sideslip_offset: float  # d_gamma: crab sideslip minus the planner's sideslip [rad]
    integrating: bool  # whether the integral was integrated at this step (anti-windup)


#: The estimator's state before any sample: nothing estimated.
ZERO_ESTIMATE = EstimatorState(*(0.0,) * 9, False)


class CrabReference(NamedTuple):
    """The water-relative (crab) reference at one sample, and the rates of its offsets."""

    psi: float  # crab heading psi_c [rad], wrapped
    u: float  # surge through the water u_w [m/s]
    v: float  # sway through the water v_w [m/s]
    r: float  # yaw rate r_c [rad/s]
    du: float  # u_w' [m/s^2]
    dv: float  # v_w' [m/s^2]
    wx: float  # water-relative path velocity W along odom +x [m/s]
    wy: float  # along odom +y [m/s]
    course_offset_d: float  # d_theta' [rad/s]
    sideslip_offset_d: float  # d_gamma' [rad/s]
    r_ff: float  # r_c without the guidance pull (what dr_c differentiates) [rad/s]


def crab_reference(p: ShipParams, g: RobustGains, ref, current_x: float, current_y: float,
                   course_offset: float, sideslip_offset: float, x_e: float = 0.0,
                   y_e: float = 0.0, integral_x: float = 0.0,
                   integral_y: float = 0.0) -> CrabReference:
    """Return the crab reference for planner sample ref, current estimate and offsets.

    See the module docstring, section 2. Raises ArithmeticError if the sideslip leaves
    |gamma| < GAMMA_MAX (the sway dynamics of the reference are singular there).
    """
    cr_, sr_ = math.cos(ref.psi), math.sin(ref.psi)
    p1x, p1y = cr_ * ref.u - sr_ * ref.v, sr_ * ref.u + cr_ * ref.v
    a1, a2 = ref.du - ref.r * ref.v, ref.dv + ref.r * ref.u
    p2x, p2y = cr_ * a1 - sr_ * a2, sr_ * a1 + cr_ * a2
    beta = math.atan2(p1y, p1x)
    beta_d = (p1x * p2y - p1y * p2x) / (p1x * p1x + p1y * p1y)
    gamma_r = math.atan2(ref.v, ref.u)
    wx, wy = p1x - current_x, p1y - current_y
    w2 = wx * wx + wy * wy
    eps2 = g.min_water_speed * g.min_water_speed
    n = max(w2, eps2)
    theta = beta + course_offset
    # Guidance: the course the ship should make good through the water.
    gx = wx - g.guidance_gain * x_e - integral_x
    gy = wy - g.guidance_gain * y_e - integral_y
    weight = min(1.0, w2 / eps2, (gx * gx + gy * gy) / eps2)
    pull = g.course_gain * weight * wrap_angle(math.atan2(gy, gx) - theta)
    pull = max(-g.pull_max, min(g.pull_max, pull))
    course_ff = (wx * p2y - wy * p2x) / n  # the course rate of W
    # The crab's course rate, bounded so that its sideslip equilibrium
    # tan(gamma) = -m11 theta' / (d22 + m22 w'/w) stays below GAMMA_MAX.
    bound = min(g.course_rate_max, 0.5 * p.d22 * math.tan(GAMMA_MAX - 0.1) / p.m11)
    theta_d = max(-bound, min(bound, course_ff + pull))
    course_offset_d = theta_d - beta_d
    gamma = gamma_r + sideslip_offset
    if not abs(gamma) < GAMMA_MAX:
        raise ArithmeticError(f'the crab reference sideslip reached {gamma:.3g} rad')
    cg, sg = math.cos(gamma), math.sin(gamma)
    # w' / w, kept where the sideslip dynamics stay stable (d22 + m22 w' / w > 0, as the
    # planner's check_feasible demands of the path): only when W shrinks fast, near w = 0.
    rate = max((wx * p2x + wy * p2y) / n, -0.5 * p.d22 / p.m22)
    den = (p.m11 - p.m22) * cg
    gamma_d = ((p.d22 + p.m22 * rate) * sg + p.m11 * theta_d * cg) / den
    w = math.sqrt(w2)
    w_d = w * rate
    return CrabReference(wrap_angle(theta - gamma), w * cg, w * sg, theta_d - gamma_d,
                         w_d * cg - w * sg * gamma_d, w_d * sg + w * cg * gamma_d, wx, wy,
                         course_offset_d, gamma_d - (beta_d - ref.r),
                         course_ff - ((p.d22 + p.m22 * rate) * sg
                                      + p.m11 * course_ff * cg) / den)


def robust_law(p: ShipParams, g: RobustGains, limits: ActuatorLimits, x, y, psi, u, v, r, ref,
               crab: CrabReference, dr_c: float, est: EstimatorState) -> Command:
    """Return the command of the law (section 3) for a state, crab reference and estimates.

    Pure: est.integrating says whether iota' = k_i X_e enters the derivatives of alpha.
    """
    mu = p.m11 / p.m22
    kap = g.k + g.k1
    c, s = math.cos(psi), math.sin(psi)
    uc, vc = c * est.current_x + s * est.current_y, -s * est.current_x + c * est.current_y
    ur, vr = u - uc, v - vc  # through the water
    x_e, y_e = x - ref.x, y - ref.y
    psi_e = wrap_angle(psi - crab.psi)
    u_e, v_e, r_e = ur - crab.u, vr - crab.v, r - crab.r
    ex, ey = c * x_e + s * y_e, -s * x_e + c * y_e  # R^T X_e
    rl1 = crab.u - (c * crab.wx + s * crab.wy)  # R^T lambda, lambda = R U_w - W
    rl2 = crab.v - (-s * crab.wx + c * crab.wy)
    a_u, a_v = -kap * ex, -kap * ey
    a_u_d = -kap * u_e - kap * rl1 + r * a_v
    a_v_d = -kap * v_e - kap * rl2 - r * a_u
    z_u, z_v = u_e - a_u, v_e - a_v
    f_u = mu * z_v * crab.r - g.c4 * z_u * z_v * z_v
    tau1 = a_u_d - g.c1 * z_u - ex + f_u
    tau_u = p.m11 * (tau1 + crab.du) - p.m22 * vr * r + p.d11 * ur - est.bias_u
    tau_u_applied = max(-limits.tau_u_max, min(limits.tau_u_max, tau_u))

    dr22 = p.d22 / p.m22
    delta_v = (-mu * a_u * crab.r - dr22 * v_e - crab.dv - mu * crab.u * crab.r
               - dr22 * crab.v + est.bias_v / p.m22 - a_v_d)
    sigma = psi_e - g.kv * mu * ur * z_v
    a_r = -g.cr * sigma
    z_r = r_e - a_r
    z_v_d = -mu * ur * r_e - mu * z_u * crab.r + delta_v
    ur_d = (p.m22 * vr * r - p.d11 * ur + tau_u_applied + est.bias_u) / p.m11
    a_r_d = -g.cr * (r_e - g.kv * mu * (ur_d * z_v + ur * z_v_d))
    tau3 = a_r_d - sigma - g.c * z_r
    tau_r = p.m33 * (tau3 + dr_c) - (p.m11 - p.m22) * ur * vr + p.d33 * r - est.bias_r

    tau_u_out, tau_r_out, saturated = limits.clip(tau_u, tau_r)
    v4 = lyapunov_v4(x_e, y_e, psi_e, z_u, z_v, z_r)
    diag = Diagnostics(x_e, y_e, psi_e, z_u, z_v, z_r, v4, a_u, a_v, a_r,
                       a_u_d, a_v_d, a_r_d, tau_u, tau_r)
    return Command(tau_u_out, tau_r_out, saturated, diag)


def lumped_force(p: ShipParams, psi, u, v, r, current_x, current_y) -> tuple:
    """Return g(nu, psi; V) of the estimator (section 1): M nu' = tau + g + b over ground."""
    c, s = math.cos(psi), math.sin(psi)
    uc, vc = c * current_x + s * current_y, -s * current_x + c * current_y
    ur, vr = u - uc, v - vc
    return (p.m22 * vr * r - p.d11 * ur + p.m11 * r * vc,
            -p.m11 * ur * r - p.d22 * vr - p.m22 * r * uc,
            (p.m11 - p.m22) * ur * vr - p.d33 * r)


class RobustController:
    """The robust tracking law: measured state and reference in, (tau_u, tau_r) out.

    Same interface as :class:`ship_controller.backstepping.BacksteppingController`; it keeps
    the estimator's state between calls, advanced by the elapsed time of the references (or
    dt, the control period, when that is not usable). :attr:`estimate` is the state after
    the last call, :attr:`crab` the crab reference it used.
    """

    def __init__(self, params: ShipParams, gains: RobustGains = RobustGains(),
                 limits: ActuatorLimits = ActuatorLimits(), dt: float = 0.02,
                 initial: EstimatorState = ZERO_ESTIMATE):
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ConfigError(f'dt: the control period must be a positive number, got {dt!r}')
        for name in ('observer_gain', 'observer_gain_r', 'current_gain'):
            if getattr(gains, name) * dt >= 1.0:
                raise ConfigError(f'{name}: {getattr(gains, name):g} 1/s times the control '
                                  f'period {dt:g} s must be below 1 (the discrete observer '
                                  f'is unstable otherwise)')
        self.p = params
        self.g = gains
        self.limits = limits
        self.dt = dt
        self.estimate = initial
        self.crab: Optional[CrabReference] = None
        self._last = None  # (t, psi, u, v, r, tau_u, tau_r, saturated, r_c - r_r) of last call

    def compute(self, x, y, psi, u, v, r, ref) -> Command:
        """Return the command for ship state (x, y, psi, u, v, r) tracking reference ref.

        Advances the estimator by the time since the previous call first.
        """
        p, g, est, last = self.p, self.g, self.estimate, self._last
        bu, bv, br = est.bias_u, est.bias_v, est.bias_r
        vx, vy = est.current_x, est.current_y
        ix, iy = est.integral_x, est.integral_y
        d_theta, d_gamma = est.course_offset, est.sideslip_offset
        x_e, y_e = x - ref.x, y - ref.y
        if last is None:
            h = 0.0
            if vx or vy:  # a given current estimate: start the crab course on W's course
                cr_, sr_ = math.cos(ref.psi), math.sin(ref.psi)
                p1x, p1y = cr_ * ref.u - sr_ * ref.v, sr_ * ref.u + cr_ * ref.v
                d_theta = wrap_angle(math.atan2(p1y - vy, p1x - vx) - math.atan2(p1y, p1x))
        else:
            h = ref.t - last[0]
            if not 0.0 < h <= MAX_GAP_PERIODS * self.dt:
                h = self.dt
            t0, psi0, u0, v0, r0, tu0, tr0, _, _ = last
            g0 = lumped_force(p, psi0, u0, v0, r0, vx, vy)
            g1 = lumped_force(p, psi, u, v, r, vx, vy)
            lu, lr = g.observer_gain, g.observer_gain_r
            bu += lu * (p.m11 * (u - u0) - h * (tu0 + 0.5 * (g0[0] + g1[0]) + bu))
            bv += lu * (p.m22 * (v - v0) - h * (0.5 * (g0[1] + g1[1]) + bv))
            br += lr * (p.m33 * (r - r0) - h * (tr0 + 0.5 * (g0[2] + g1[2]) + br))
            # Move a share of the surge/sway force into the current estimate.
            share = h * g.current_gain
            k = p.m11 - p.m22
            rr = r
            det = p.d11 * p.d22 - k * k * rr * rr
            if det < 0.5 * p.d11 * p.d22:  # A(r) near singular: use the bounded yaw rate
                rr = math.copysign(math.sqrt(0.5 * p.d11 * p.d22) / abs(k), r)
                det = 0.5 * p.d11 * p.d22
            dcu = share * (p.d22 * bu - k * rr * bv) / det  # A^-1 (b_u, b_v), body frame
            dcv = share * (-k * rr * bu + p.d11 * bv) / det
            c, s = math.cos(psi), math.sin(psi)
            vx += c * dcu - s * dcv
            vy += s * dcu + c * dcv
            bu -= share * bu
            bv -= share * bv
            speed = math.hypot(vx, vy)
            if speed > g.current_max:
                vx, vy = vx * g.current_max / speed, vy * g.current_max / speed
            if self.crab is not None:  # explicit Euler on the crab offsets
                d_theta = wrap_angle(d_theta + h * self.crab.course_offset_d)
                d_gamma += h * self.crab.sideslip_offset_d
        integrating = (g.ki > 0.0 and math.hypot(x_e, y_e) < g.integral_radius
                       and not (last is not None and last[7]))
        if integrating and h > 0.0:
            ix += h * g.ki * x_e
            iy += h * g.ki * y_e
            mag = math.hypot(ix, iy)
            if mag > g.integral_max:
                ix, iy = ix * g.integral_max / mag, iy * g.integral_max / mag
        crab = crab_reference(p, g, ref, vx, vy, d_theta, d_gamma, x_e, y_e, ix, iy)
        rc_off = crab.r_ff - ref.r
        dr_c = ref.dr + ((rc_off - last[8]) / h if last is not None and h > 0.0 else 0.0)
        new = EstimatorState(vx, vy, bu, bv, br, ix, iy, d_theta, d_gamma, integrating)
        cmd = robust_law(p, g, self.limits, x, y, psi, u, v, r, ref, crab, dr_c, new)
        # Commit only now: a call that raised leaves the state as it was.
        self.estimate, self.crab = new, crab
        self._last = (ref.t, psi, u, v, r, cmd.tau_u, cmd.tau_r, cmd.saturated, rc_off)
        return cmd

    def safe_compute(self, x, y, psi, u, v, r, ref) -> Outcome:
        """Return the command to send (backstepping.safe; a raising call changes no state)."""
        return safe(self.compute, x, y, psi, u, v, r, ref)
