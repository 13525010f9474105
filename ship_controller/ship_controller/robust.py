"""Robust tracking law: the paper's backstepping in water-relative velocities, with estimates.

The paper's law (:mod:`ship_controller.backstepping`) assumes calm water. In a current V_c the
ship moves over ground with nu but through the water with nu_rho = nu - (R^T V_c, 0), and the
model (4) holds for nu_rho, not for nu (Fossen 2011, property 10.1, for an irrotational
constant current). An underactuated ship must therefore crab: hold a heading off the path's
tangent so that its sway through the water stays what its unactuated sway equation allows.
This law keeps the paper's error states, gains and time-parametrised reference, and adds a
state filter and estimator (1), a crab reference with guidance (2), and a law (3) whose
demands stay bounded and whose convergence does not fade with speed.

1. State filter and estimator (from the measured odometry only)
---------------------------------------------------------------
The odometry gives the velocity over ground, so the kinematics residual eta' - R(psi) nu is
zero: the current cannot be seen in the kinematics, only in the dynamics. With a constant
current V = (V_x, V_y) (odom) and constant body forces b = (b_u, b_v, b_r), the model over
ground is

    M nu' = tau + g(nu, psi; V) + b,
    g     = f(nu_rho) + M (r v_c, -r u_c, 0),   (u_c, v_c) = R(psi)^T V,  nu_rho = nu - nu_c,
    f(nu) = (m22 v r - d11 u, -m11 u r - d22 v, (m11 - m22) u v - d33 r)     (eq. (4))

State filter. The law does not use the raw odometry (whose noise its gains would amplify
into the actuators) but a filtered state s_hat = (x, y, psi, u, v, r): every period the
model above, with the command sent last (after the limits), V_hat and b_hat, predicts s over
h (Heun's method: ``predict``), and the prediction is corrected by a share a = 1 - exp(-l h)
of the innovation, l = ``pose_filter`` for x, y, psi and ``velocity_filter`` for u, v, r
(.inf: no filtering). The model carries the prediction, so in calm water with the nominal
model the filter adds no lag (its innovation is the integration error only).

Force observer. b_hat_k = b_hat_k-1 + L a_v M (nu_k - nu_pred): continuously
b_hat' = L l_v M (nu - nu_hat), with l_v = a_v / h the velocity filter's rate, so that the
filter and the observer form the second-order observer s^2 + l_v s + L l_v per channel,
which for l_v >> L is the first-order force filter of bandwidth L (``observer_gain`` in
surge and sway, ``observer_gain_r`` in yaw; L h < 1 is required). Without a velocity filter
(a_v = 1) it is b_hat_k += L (M (nu_k - nu_k-1) - h (tau + g + b_hat)): the momentum-form
observer of a first-order filter, b_hat' = L (b - b_hat).

Current estimate: only what needs a crab angle. A force across the hull and a current
across the hull need the same crab angle in steady straight motion (both give the ground
sway d_v / d22 with d_v = d22 v_c + b_v), but a force along the hull (a head wind, an error
of the surge model) needs thrust, not a crab angle. So every period a share L_V h of the
sway force estimate (``current_gain`` L_V) is moved into the current estimate across the
hull,

    delta v_c = h L_V b_hat_v / d22,   V_hat += R(psi) (0, delta v_c),
    b_hat_v <- (1 - h L_V) b_hat_v,    b_hat_u <- b_hat_u - (m11 - m22) r delta v_c

(the surge line of g changes by (m11 - m22) r delta v_c with it: the total force the
estimator explains is unchanged), and b_hat_u stays a force the surge command answers.
A current along the hull is therefore first a surge force; as the ship turns, the hull's
sway direction sweeps and the current estimate takes it over. |V_hat| is clamped to
``current_max``.

2. Crab reference (water-relative feedforward) and guidance
-----------------------------------------------------------
From the planner's reference (x_r, y_r, psi_r, u_r, v_r, r_r, du, dv, dr): the path velocity
P1 = R(psi_r) (u_r, v_r), acceleration P2 = R(psi_r) (du - r_r v_r, dv + r_r u_r), course
beta = atan2(P1), beta' = (P1 x P2) / |P1|^2 and the planner's sideslip
gamma_r = atan2(v_r, u_r) (psi_r = beta - gamma_r). The reference ship moves along the path
through the water with W = P1 - V_hat (V_hat treated as constant: W' = P2), with its own
sway dynamics. Its course theta and sideslip gamma are kept as offsets from the planner's
(two states d_theta, d_gamma, so that with V_hat = 0 and no guidance the crab reference *is*
the planner's).

Guidance. The course theta is pulled towards the axis of G, the water velocity that also
closes the position error X_e = (x - x_r, y - y_r) at no more than the approach speed:

    G = L - U_a X_e / sqrt(|X_e|^2 + (U_a / kappa_g)^2) - iota,
    U_a = max(``approach_speed``, ``approach_ratio`` |P1|),

(L = W, or W extrapolated where it is about to reverse: *Anticipation* below), a
line-of-sight guidance towards the reference point with the look-ahead distance
U_a / kappa_g (``guidance_gain`` kappa_g), which scales with the path speed: near the path
G ~ W - kappa_g X_e, so a cross-track error decays at the rate kappa_g at any speed (the
water course turns by kappa_g y_e / |W| and the ship makes good |W| times that); far from
it (|X_e| >> U_a / kappa_g) the ship goes for the reference point itself, at the path's
velocity plus U_a towards the point, and so always closes on it (U_a > 0, and the surge's
own correction below adds speed only while the bow points at it).

Which axis. With gt, gn the components of G along and across the path:

* ``max_crab`` > pi/2 (the default): the axis is G's course, bow first. Where the current is
  faster than the path (W points against the path, e.g. at the paper's sinusoid's peaks,
  where the path moves at 0.03 m/s), the ship turns to stem the current, as a skipper
  holding a slow point in a tide does. That turn is as fast as the yaw bounds allow, no
  faster.
* ``max_crab`` <= pi/2: the ship never turns round. The axis is atan(gn / gt) gt^2 / (gt^2 +
  eps^2): G's course bow first where gt > 0, stern first (the ship goes astern, at most
  ``astern_speed``) where gt < 0, and back to the path's course between, where G lies
  across the path and neither is possible; the deviation is held within +-max_crab of the
  path's course (CrabReference.sector says when it was held). Between the two, the reference
  cannot move with W: the ship slips along and across the path there (measured in
  docs/robust_law.md).

Anticipation. Where the current is about as fast as the path (the paper's sinusoid's peaks),
W passes near zero and its course turns through pi within a second or two, far faster than a
ship whose yaw moment is limited can turn (a pi turn within the reference's bounds takes
2 T_h = pi / r_ref + r_ref / a_ref: 12 s at 20 N m for the paper's ship, 1.4 s unlimited).
Following W's course would start that turn at the reversal and end it T_h too late, with the
reference point moving away all the while. So where W would reach zero within a lead time
T = ``anticipation`` T_h (|W| < T |P2|), the guidance aims at W extrapolated by a share of
it, W + T (1 - |W| / (T |P2|)) P2 (W itself wherever |W| >= T |P2|, so the
extrapolation fades in continuously and is off along the rest of a path): the turn starts
about T_h before the reversal and is centred on it (measured: 96/100 runs below 0.25 m at
30 N / 20 N m against 92 without it). The reference still moves with W itself.

The pull is k_theta times the course error (``course_gain``), at most ``pull_max``, faded by
min(1, |G|^2 / eps^2) where G vanishes, and no faster than a course that can still stop at its
target with the yaw-acceleration bound (sqrt(2 a_bar / |slope| |error|), slope = d r_c /
d theta', about 5 for the paper's ship: a change of course rate is first a yaw rate five
times as large, until the sideslip builds). Its change per period is at most h a_ref, and
h a_ref / |slope| where |G| < eps: there G's course turns with every small change of G, and
a pull that follows it at a_ref swings the heading back and forth (measured without limits:
at 3 rad/s, beyond the bound, while W stays near zero); so there the reference's yaw rate
changes at most at a_ref. The
course rate feedforward is the course rate of the vector the guidance aims at, (L x P2) /
max(|L|^2, eps^2) with L = W or its extrapolation (eps = ``min_water_speed``), or the path's
beta' where the deviation is held at max_crab. The course
rate theta' is bounded by B = min(``course_rate_max``, d22 tan(GAMMA_MAX - 0.1) / (2 m11))
(so that the sideslip equilibrium tan(gamma) = -m11 theta' / (d22 + m22 w'/w) stays below
GAMMA_MAX) and by the reference yaw-rate bound (in a steady turn r_c = theta').

Sideslip and speed. The reference moves with W's component along its own course, signed:
w = W . c_theta (at least -``astern_speed``), w' = P2 . c_theta + theta' W . c_theta_perp, and

    gamma' = [(d22 + m22 rho) sin(gamma) + m11 theta' cos(gamma)] / ((m11 - m22) cos(gamma)),
    rho    = max(w' / w, -d22 / (2 m22))  where |w| >= eps, else 0,
    d_theta' = theta' - beta',  d_gamma' = gamma' - (beta' - r_r),
    psi_c = theta - gamma,  u_w = w cos(gamma),  v_w = w sin(gamma),  r_c = theta' - gamma',
    du_w = w' cos(gamma) - w sin(gamma) gamma',  dv_w = w' sin(gamma) + w cos(gamma) gamma'.

gamma' is the planner's sideslip ODE (planner.py) divided by w, which holds for either sign
of w (the sway equation is invariant under (u, v) -> -(u, v)); so m22 dv_w + d22 v_w +
m11 u_w r_c = 0 holds exactly (tested) wherever rho = w'/w; where |w| < eps (a reference at
rest in the water cannot hold a sway velocity) and where rho is clamped it holds only
approximately. The offsets are integrated with the control period (explicit Euler; the
sideslip dynamics are stable with rate at least d22 / (2 (m22 - m11)) = 1 1/s, so
h = 0.02 s is ample).

The yaw acceleration of the crab reference needs the third derivative of the path, which a
Reference sample does not carry: dr_c = dr + (backward difference of r_ff - r_r over the last
period), r_ff the r_c without the pull (smooth: it does not contain the measured X_e); that
addition to the planner's dr is held within the reference's yaw-acceleration bound (the
planner's own is feasible: it checks its feedforward against the limits). This is the only
derivative not computed exactly; it enters only the feedforward of tau_r.

Yaw bounds (:func:`yaw_bounds`). r_bar = ``yaw_rate_max``, a_bar = ``yaw_accel_max``; 0 (the
default) derives them from the yaw-moment limit: r_bar = tau_r_max / d33 (the steady turn the
whole moment holds) and a_bar = 0.9 tau_r_max / m33, and without a limit 3 rad/s and
30 rad/s^2 (what the paper's calm-water start takes: a 1.37 rad turn within about 1.2 s).
At a surge speed u through the water the rate bound is at most tau_r_max / |N(u)|, with
N(u) = d33 + (m11 - m22) m11 u^2 / d22 the yaw moment per unit rate of a steady turn
(:func:`turn_damping`: the Munk moment of the turn's sway; for the paper's ship N = 50 -
100 u^2, negative above 0.71 m/s: the ship is directionally unstable there and a turn must be
slow enough for the moment to stop it). The reference keeps 0.85 r_bar and 0.5 a_bar (the
rest is the feedback's); the command keeps 0.95 r_bar and 0.95 a_bar (below), so that the
tracking loop's overshoot stays within r_bar.

3. The law: the paper's, on water-relative velocities, with bounded demands
---------------------------------------------------------------------------
With the filtered state, nu_rho = (u - u_c_hat, v - v_c_hat, r), X_e = (x - x_r, y - y_r),
psi_e = wrap(psi - psi_c), U_e = (u_rho - u_w, v_rho - v_w), r_e = r - r_c,
kappa = k + k1:

    X_e'    = R U_e + lambda,  lambda = R U_w - W            (exact for V = V_hat constant)
    s       = 1 / sqrt(1 + (kappa |X_e| / U_a)^2)            (|alpha| < U_a)
    f       = max(cos(psi_e), 0)^2       (``align_surge`` and a yaw-moment limit; else 1)
    alpha_u = -f kappa s (R^T X_e)_1  (at least -``astern_speed`` - u_w)
    alpha_v = -w_v kappa s (R^T X_e)_2                      (``sway_position_weight`` w_v)
    alpha_u' = f s (-kappa (u_e + (R^T lambda)_1) - r kappa (R^T X_e)_2)
               + (s'/s) alpha_u + f' alpha_u / f,   s'/s = -s^2 ((kappa/U_a)^2 X_e . X_e'
               - (kappa |X_e| / U_a)^2 U_a' / U_a),  f' = -2 cos(psi_e) sin(psi_e) r_e
    alpha_v' = w_v s (-kappa (v_e + (R^T lambda)_2) + r kappa (R^T X_e)_1) + (s'/s) alpha_v
    z_u, z_v = U_e - alpha,   f_u = mu z_v r_c - c4 z_u z_v^2
    tau_1   = alpha_u' - c1 z_u - f s (R^T X_e)_1 + f_u
    tau_u   = m11 (tau_1 + du_w) - m22 v_rho r + d11 u_rho - b_hat_u
    delta_v = -mu alpha_u r_c - (d22/m22) v_e - dv_w - mu u_w r_c - (d22/m22) v_w
              + b_hat_v / m22 - alpha_v'
    sigma   = psi_e - q mu u_rho z_v,  alpha_r = -c_r sigma
    z_v'    = -mu u_rho r_e - mu z_u r_c + delta_v
    alpha_r' = -c_r (r_e - q mu (u_rho' z_v + u_rho z_v'))
    r_d     = sat(r_c + alpha_r),   z_r = r - r_d
    r_dd    = sat_a(sat' (dr_c + alpha_r' - sigma) - c z_r)
    tau_r   = m33 r_dd - (m11 - m22) u_rho v_rho + d33 r - b_hat_r

with u_rho' = (m22 v_rho r - d11 u_rho + tau_u (after limits) + b_hat_u) / m11 and q = ``kv``
the weight of z_v in V3 = V2 + (q z_v^2 + psi_e^2) / 2. sat is the identity up to 0.85 r_bar
and a tanh to 0.95 r_bar beyond (:func:`soft_clip`, C^1, slope sat'), sat_a the same for
a_bar (0.85 and 0.95 of it): the law never asks for a yaw rate beyond r_bar nor a yaw
acceleration beyond a_bar, and at the rate bound (sat' -> 0) the cross term sigma fades,
so the ship settles below r_bar rather than beyond it. Saturation priority, yaw first:
while the last yaw command was beyond tau_r_max, tau_u may hold the water speed
(d11 u_rho - m22 v_rho r - b_hat_u) or slow the ship, not speed it up (a faster ship needs
more yaw moment to turn, N(u) above); and with a yaw-moment limit the surge correction is
scaled by f (no speeding up while turning round).

With V_hat = 0, b_hat = 0, kappa_g = 0, no filter, w_v = 1, f = 1 (``align_surge`` false),
s = 1 (U_a -> inf) and no bounds these are the paper's exact law term by term (tested).
lambda is computed as R U_w - W, which is the paper's (R - R_r) U_r when the crab reference
is the planner's, and stays exact when the guidance turns theta away from W's course. Every
derivative of the virtual controls is exact (tested against finite differences along a
closed loop in current and constant forces, with w_v = 0.5 and the approach scale active).
Diagnostics carry these error states and V4 of (49) (:func:`ship_controller.backstepping.
lyapunov_v4`) on the crab errors; diag.tau_u and diag.tau_r are the raw demands.

Why alpha_v is off by default (w_v = 0). The paper's alpha_v = -kappa (R^T X_e)_2 enters the
heading through sigma: on a straight path it holds the bow at q mu kappa u y_e away from the
path (z_v = v_e + kappa y_e, and sigma -> 0 sets psi_e = q mu u z_v), a cross-track
*divergence* of rate q mu kappa u^2 (mu = 0.8, kappa = 0.04: 0.072 1/s at 1.5 m/s), not the
lateral convergence the paper's argument suggests; with the guidance's convergence kappa_g
the net rate kappa_g - q mu kappa u^2 changed sign near 1.25 m/s. With w_v = 0 the cross-track
error is the guidance's alone and decays at kappa_g at every speed (measured: 0.053 1/s from
0.3 to 3.0 m/s); sigma keeps q mu u_rho v_e, the sway velocity error's share.

Integral action and anti-windup. The force observer is the integral action of the actuated
channels (b_hat integrates the momentum residual, so a constant force or current leaves no
standing error: tested), and the current estimate that of the crab. An integral of the
cross-track error is available as well: iota = I n, I' = k_i X_e . n, with n the unit normal
to the left of the path's velocity P1 (an integral LOS, Borhaug, Pavlov and Pettersen 2008,
on any path: in the path's frame, so that on a circle the integral of a standing radial
offset grows, where an integral in odom would rotate with it and average out), entering the
guidance G, integrated only while |X_e| < ``integral_radius`` and the last command was not
saturated by the actuator limits (conditional integration), |I| clamped to
``integral_max``; the estimator and the filter use the command after the limits, so they do
not wind up either. Its default gain is 0: on the paper's ship the estimator removes every
constant offset. A hull the nominal model fits badly in turns (CyberShip II: a sway force
from the yaw rate, d23 = 7.25 kg m/s, eight times its sway damping, which the diagonal model
drops) leaves a standing offset proportional to the sideslip error over kappa_g; the vessel
file then sets k_i (docs/vessels.md).

What is and is not proven
-------------------------
* If V_hat = V and b_hat = b are exact and constant (a constant current, a constant yaw
  moment, b_u = b_v = 0), no guidance, w_v = 1, f = s = 1, |w| >= eps, no bound active and
  theta = atan2(W), the closed loop in (X_e, z_u, z_v, psi_e, z_r) is the paper's closed loop
  (38)/(48) in water-relative variables, and the paper's ultimate boundedness argument, with
  the errata fixed as in backstepping.py, carries over unchanged (ultimate boundedness, not
  asymptotic stability).
* The default structure (w_v = 0, guidance kappa_g) is the cascade of line-of-sight path
  following: the heading tracks the guidance course, the surge the reference speed, and the
  unactuated sway is a stable internal dynamic (d22 > 0). For straight paths such cascades
  are proven uniformly globally asymptotically stable in calm water and, with integral
  action, in a constant current (Borhaug, Pavlov and Pettersen 2008; Caharija et al.,
  IEEE TCST 2016); no proof is claimed for this law's combination with the backstepping, the
  time-parametrised along-track error, curved paths, the estimator (no separation principle
  holds for this nonlinear loop), the bounds or the saturation; nor for the behaviour while
  |w| < eps (the reference then is not feasible), for time-varying currents, wind and model
  mismatch. These are measured instead (docs/robust_law.md, scripts/robust_targets.py).

The law is deterministic: its state (the filter, the estimates, the integral, the crab
offsets and the previous sample) advances only in :meth:`RobustController.compute`, by the
elapsed reference time (or the control period dt given at construction when that is not
usable), and a call that raises leaves it unchanged.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from ship_controller.backstepping import (Command, Diagnostics, lyapunov_v4, Outcome,
                                          safe)
from ship_core.config import ConfigError, param, validate
from ship_core.frames import wrap_angle
from ship_core.limits import ActuatorLimits
from ship_core.model import kinematics, ShipParams

#: Largest sideslip |gamma| of the crab reference [rad] (its ODE divides by cos(gamma)).
GAMMA_MAX = 1.2
#: A period longer than this many control periods since the last sample is not trusted.
MAX_GAP_PERIODS = 10.0
#: The yaw-rate and yaw-acceleration bounds without a yaw-moment limit [rad/s, rad/s^2].
UNLIMITED_YAW_RATE = 3.0
UNLIMITED_YAW_ACCEL = 30.0
#: The reference's share of the yaw-rate bound and of the yaw-acceleration bound; the rest
#: is left to the feedback, and the command's soft limits start there (their knee).
REFERENCE_RATE_SHARE = 0.85
REFERENCE_ACCEL_SHARE = 0.5
#: The command's share of the bounds: the yaw rate asked for stays below it, leaving the
#: tracking loop's overshoot (about 2 %) within the bound.
COMMAND_SHARE = 0.95


@dataclass(frozen=True)
class RobustGains:
    """Gains of the robust law: the paper's six, guidance, estimator, filter, bounds."""

    k: float = param(0.03, 'position gain k (K = k I)', '1/s', gt=0.0)
    k1: float = param(0.01, 'position gain k1 (K1 = k1 I)', '1/s', ge=0.0)
    c1: float = param(10.0, 'surge error gain c1', '1/s', gt=0.0)
    cr: float = param(3.0, 'heading gain c_r', '1/s', gt=0.0)
    c: float = param(10.0, 'yaw-rate error gain c', '1/s', gt=0.0)
    c4: float = param(1.0, 'cross-term gain c4 of f_u (52)', 's/m^2', ge=0.0)
    kv: float = param(1.0, 'weight q of z_v in V3 = V2 + (q z_v^2 + psi_e^2) / 2 (the paper: '
                      '1); the heading answers a sway error by q mu u z_v', gt=0.0)
    sway_position_weight: float = param(
        0.0, 'weight w_v of the position error in the sway virtual control, alpha_v = '
        '-w_v kappa s (R^T X_e)_2 (1: the paper; 0: the cross-track error is left to the '
        'guidance, whose convergence does not fade with speed)', ge=0.0, le=1.0)
    approach_speed: float = param(0.3, 'smallest speed at which a large position error is '
                                  'closed (guidance and surge)', 'm/s', gt=0.0)
    approach_ratio: float = param(1.0, 'the approach speed as a multiple of the path speed '
                                  '(the larger of this and approach_speed)', ge=0.0)
    align_surge: bool = param(True, 'with a yaw-moment limit, the surge correction counts as '
                              'far as the bow points along the heading reference, '
                              'cos(psi_e)^2 (false: fully, as the paper law)',
                              choices=(True, False))
    astern_speed: float = param(0.1, 'fastest surge astern through the water the law asks '
                                'for', 'm/s', ge=0.0)
    max_crab: float = param(math.pi, 'largest angle between the crab course and the path '
                            'course; above pi/2 a current faster than the path is stemmed bow '
                            'first, at or below pi/2 the ship never turns round and goes '
                            'astern instead', 'rad', gt=0.0, le=math.pi)
    yaw_rate_max: float = param(0.0, 'bound of the yaw rate the law asks for, used as given '
                                '(0: the yaw moment limit over d33 and over the steady-turn '
                                'damping N(u), or 3 rad/s without a limit)', 'rad/s', ge=0.0)
    yaw_accel_max: float = param(0.0, 'bound of the yaw acceleration the law asks for (0: '
                                 '0.9 x the yaw moment limit over m33, or 30 rad/s^2 without '
                                 'a limit)', 'rad/s^2', ge=0.0)
    velocity_filter: float = param(5.0, 'bandwidth of the state filter on the measured '
                                   'velocities (.inf: none)', '1/s', gt=0.0, allow_inf=True)
    pose_filter: float = param(2.0, 'bandwidth of the state filter on the measured position '
                               'and heading (.inf: none)', '1/s', gt=0.0, allow_inf=True)
    ki: float = param(0.0, 'integral gain k_i of the cross-track error (iota = I n on the '
                      "path's left normal n, dI / dt = k_i X_e . n)", '1/s^2', ge=0.0)
    integral_radius: float = param(0.5, 'integrate only while the position error is below',
                                   'm', gt=0.0)
    integral_max: float = param(0.2, 'largest magnitude I of the integral term iota', 'm/s',
                                ge=0.0)
    observer_gain: float = param(3.0, 'bandwidth L of the surge and sway force observer',
                                 '1/s', ge=0.0)
    observer_gain_r: float = param(1.0, 'bandwidth L of the yaw moment observer', '1/s',
                                   ge=0.0)
    current_gain: float = param(0.5, 'rate L_V at which the sway force estimate becomes the '
                                'current estimate', '1/s', ge=0.0)
    current_max: float = param(2.0, 'largest magnitude of the current estimate', 'm/s',
                               ge=0.0)
    course_gain: float = param(1.0, 'pull k_theta of the crab course towards the guidance '
                               'course', '1/s', ge=0.0)
    pull_max: float = param(1.0, 'largest rate at which the crab course turns towards the '
                            'guidance course', 'rad/s', gt=0.0)
    course_rate_max: float = param(0.5, 'largest course rate of the crab reference (keeps its '
                                   'sideslip below GAMMA_MAX)', 'rad/s', gt=0.0)
    guidance_gain: float = param(0.05, 'kappa_g: the cross-track convergence rate of the '
                                 'guidance near the path', '1/s', ge=0.0)
    anticipation: float = param(1.0, 'lead of the crab course where the water-relative path '
                                'velocity turns faster than the ship can, in half-times of a '
                                'pi turn within the yaw bounds (0: none)', ge=0.0)
    min_water_speed: float = param(0.02, 'eps: below this water-relative path speed the crab '
                                   'course rate is limited', 'm/s', gt=0.0)

    def __post_init__(self):
        validate(self)


class YawBounds(NamedTuple):
    """The yaw-rate and yaw-acceleration bounds of the law (see :func:`yaw_bounds`)."""

    rate: float  # r_bar: the commanded yaw rate stays below it [rad/s]
    accel: float  # a_bar: the commanded yaw acceleration stays below it [rad/s^2]

    @property
    def reference_rate(self) -> float:
        """Return the bound of the crab reference's yaw rate [rad/s]."""
        return REFERENCE_RATE_SHARE * self.rate

    @property
    def reference_accel(self) -> float:
        """Return the bound of the crab reference's yaw acceleration [rad/s^2]."""
        return REFERENCE_ACCEL_SHARE * self.accel

    @property
    def half_turn_time(self) -> float:
        """Return half the time of a turn through pi within the reference's bounds [s]."""
        rate, accel = self.reference_rate, self.reference_accel
        return 0.5 * (math.pi / rate + rate / accel)


def turn_damping(p: ShipParams, u: float) -> float:
    """Return N(u): the yaw moment a steady turn at surge u [m/s] needs per unit yaw rate.

    In a steady turn the sway is v = -m11 u r / d22 (the sway equation), so the Munk moment
    (m11 - m22) u v adds to the damping: tau_r = N(u) r, N(u) = d33 + (m11 - m22) m11 u^2 /
    d22 [N m s]. For m22 > m11 (the paper's ship) N falls with speed and changes sign: the
    ship is directionally unstable above u = sqrt(d33 d22 / ((m22 - m11) m11)).
    """
    return p.d33 + (p.m11 - p.m22) * p.m11 * u * u / p.d22


def yaw_bounds(p: ShipParams, g: RobustGains, limits: ActuatorLimits,
               speed: float = 0.0) -> YawBounds:
    """Return the law's yaw bounds: the gains' own, else derived from the yaw-moment limit.

    r_bar = tau_r_max / d33 (the steady yaw rate the whole moment holds), a_bar =
    0.9 tau_r_max / m33; without a limit UNLIMITED_YAW_RATE and UNLIMITED_YAW_ACCEL. At a
    surge speed through the water the derived rate bound is at most tau_r_max / |N(speed)|
    (:func:`turn_damping`): the turn the yaw moment can still hold, and stop, at that speed,
    by the diagonal model. A ``yaw_rate_max`` given is used as it is: a vessel whose turns
    the diagonal model gets wrong (the KVLCC2: N(u) says 0.015 rad/s, its hull turns at
    0.044 rad/s under the whole moment) gives the rate of its own turning test.
    """
    rate = g.yaw_rate_max or min(UNLIMITED_YAW_RATE, limits.tau_r_max / p.d33)
    accel = g.yaw_accel_max or min(UNLIMITED_YAW_ACCEL, 0.9 * limits.tau_r_max / p.m33)
    if speed and math.isfinite(limits.tau_r_max) and not g.yaw_rate_max:
        rate = min(rate, limits.tau_r_max / max(abs(turn_damping(p, speed)), 1e-9))
    return YawBounds(rate, accel)


def soft_clip(x: float, limit: float, knee: float) -> tuple:
    """Return (y, dy/dx): y = x for |x| <= knee, then a tanh to |y| < limit (C^1)."""
    a = abs(x)
    if a <= knee or not math.isfinite(limit):
        return x, 1.0
    span = limit - knee
    t = math.tanh((a - knee) / span)
    return math.copysign(knee + span * t, x), 1.0 - t * t


class EstimatorState(NamedTuple):
    """Every state the law keeps between control steps (what a node should publish)."""

    current_x: float  # current estimate V_hat along odom +x [m/s]
    current_y: float  # current estimate V_hat along odom +y [m/s]
    bias_u: float  # surge force estimate b_hat_u [N] (what needs thrust)
    bias_v: float  # sway force estimate b_hat_v [N] (not yet explained by the current)
    bias_r: float  # yaw moment estimate b_hat_r [N m]
    integral_x: float  # integral term iota along odom +x [m/s]
    integral_y: float  # integral term iota along odom +y [m/s]
    course_offset: float  # d_theta: crab course minus the path's course [rad]
    sideslip_offset: float  # d_gamma: crab sideslip minus the planner's sideslip [rad]
    filter_x: float  # the state filter's position x [m] (odom)
    filter_y: float  # its position y [m]
    filter_yaw: float  # its heading psi [rad], wrapped
    filter_u: float  # its surge velocity over ground [m/s] (base_link)
    filter_v: float  # its sway velocity over ground [m/s]
    filter_r: float  # its yaw rate [rad/s]
    integrating: bool  # whether the integral was integrated at this step (anti-windup)


#: The estimator's state before any sample: nothing estimated (the filter starts at the
#: first sample).
ZERO_ESTIMATE = EstimatorState(*(0.0,) * 15, False)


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
    course_pull: float  # the guidance's share of the course rate theta' [rad/s]
    sector: bool  # the guidance course was outside the forward sector and held at max_crab


def _sideslip_rate(p: ShipParams, gamma: float, rho: float, theta_d: float) -> float:
    return (((p.d22 + p.m22 * rho) * math.sin(gamma) + p.m11 * theta_d * math.cos(gamma))
            / ((p.m11 - p.m22) * math.cos(gamma)))


def crab_reference(p: ShipParams, g: RobustGains, ref, current_x: float, current_y: float,
                   course_offset: float, sideslip_offset: float, x_e: float = 0.0,
                   y_e: float = 0.0, integral_x: float = 0.0, integral_y: float = 0.0,
                   bounds: Optional[YawBounds] = None,
                   pull_prev: Optional[float] = None, h: float = 0.0) -> CrabReference:
    """Return the crab reference for planner sample ref, current estimate and offsets.

    See the module docstring, section 2. bounds: the yaw bounds its yaw rate keeps (None:
    none); pull_prev, h: its previous course pull and the time since, for the bound of the
    pull's rate of change.
    Raises ArithmeticError if the sideslip leaves |gamma| < GAMMA_MAX (the sway dynamics of
    the reference are singular there).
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
    eps = g.min_water_speed
    theta = beta + course_offset
    # Guidance: the water velocity that also closes the position error, at most at the
    # approach speed (a look-ahead distance approach / kappa_g).
    approach = max(g.approach_speed, g.approach_ratio * math.hypot(p1x, p1y))
    scale = approach / math.hypot(math.hypot(x_e, y_e), approach / g.guidance_gain) \
        if g.guidance_gain > 0.0 else 0.0
    # Anticipation: where W turns faster than the ship can (it passes near zero within the
    # lead time T), the guidance aims at W a share of T ahead, so that the turn is centred
    # on W's reversal instead of starting there.
    lx, ly = wx, wy
    if g.anticipation > 0.0 and bounds is not None:
        lead = g.anticipation * bounds.half_turn_time
        reach, speed = lead * math.hypot(p2x, p2y), math.sqrt(w2)
        if reach > speed:  # W reaches zero within the lead time
            share = lead * (1.0 - speed / reach)
            lx, ly = wx + share * p2x, wy + share * p2y
    gx = lx - scale * x_e - integral_x
    gy = ly - scale * y_e - integral_y
    # The crab course is the axis of that velocity, bow first (along the path) or stern
    # first (against it): gt, gn its components along and across the path. Where it is
    # nearly across the path (|gt| ~ eps) the axis returns to the path's course; it never
    # leaves the sector |theta - beta| <= max_crab: the ship does not turn round.
    cb, sb = math.cos(beta), math.sin(beta)
    gt, gn = gx * cb + gy * sb, -gx * sb + gy * cb
    if g.max_crab > 0.5 * math.pi:  # bow first always: the ship may stem the current
        deviation = math.atan2(gn, gt)
    else:
        deviation = math.atan(gn / gt) * gt * gt / (gt * gt + eps * eps) if gt else 0.0
    sector = abs(deviation) > g.max_crab
    target = beta + max(-g.max_crab, min(g.max_crab, deviation))
    weight = min(1.0, (gx * gx + gy * gy) / (eps * eps))
    error = wrap_angle(target - theta)
    # The course rate of that axis without the pull: W's, or the path's in the sector bound.
    l2 = max(lx * lx + ly * ly, eps * eps)
    course_ff = beta_d if sector else (lx * p2y - ly * p2x) / l2
    gamma = gamma_r + sideslip_offset
    if not abs(gamma) < GAMMA_MAX:
        raise ArithmeticError(f'the crab reference sideslip reached {gamma:.3g} rad')
    cg, sg = math.cos(gamma), math.sin(gamma)
    # The reference moves through the water with W's component along its course theta,
    # signed (astern when negative, at most astern_speed): w = W . c_theta,
    # w' = P2 . c_theta + theta' W . c_theta_perp (a0 + a1 theta'). The sideslip ODE takes
    # rho = w'/w where |w| >= eps; nearer to zero speed it takes rho = 0 (the sway
    # equation then holds only approximately: a ship without water speed cannot hold sway).
    ct, st = math.cos(theta), math.sin(theta)
    w = wx * ct + wy * st
    a0, a1 = p2x * ct + p2y * st, -wx * st + wy * ct
    if w < -g.astern_speed:
        w, a0, a1 = -g.astern_speed, 0.0, 0.0
    k0, k1 = (a0 / w, a1 / w) if abs(w) >= eps else (0.0, 0.0)
    rho_min = -0.5 * p.d22 / p.m22  # keeps d22 + m22 rho > 0 (stable sideslip dynamics)
    # The course rate: bounded so that the sideslip equilibrium
    # tan(gamma) = -m11 theta' / (d22 + m22 w'/w) stays below GAMMA_MAX, and so that the
    # yaw rate r_c = theta' - gamma' (affine in theta') keeps the yaw bounds.
    big = min(g.course_rate_max, 0.5 * p.d22 * math.tan(GAMMA_MAX - 0.1) / p.m11)
    lo, hi = -big, big
    den = (p.m11 - p.m22) * cg
    slope = 1.0 - (p.m22 * k1 * sg + p.m11 * cg) / den  # d r_c / d theta'
    # The pull: k_theta times the course error, but no faster than a course that can still
    # stop at its target with the yaw-acceleration bound (a course acceleration of about
    # a_bar / |slope|), and at most pull_max.
    pull = g.course_gain * error
    if bounds is not None:
        stop = math.sqrt(2.0 * bounds.accel / max(abs(slope), 1.0) * abs(error))
        pull = math.copysign(min(abs(pull), stop), error)
    pull = weight * max(-g.pull_max, min(g.pull_max, pull))
    if bounds is not None:  # in a steady turn r_c = theta': the yaw-rate bound
        lo, hi = max(lo, -bounds.reference_rate), min(hi, bounds.reference_rate)

    def rates(theta_d):  # gamma' for a course rate theta'
        return _sideslip_rate(p, gamma, max(k0 + k1 * theta_d, rho_min), theta_d)

    # The pull's own rate of change: at most a_ref; where |G| < eps (its course ill-defined)
    # at most a_ref / |slope| (the yaw rate follows a change of theta' slope times over), so
    # that there the guidance turns the reference's yaw rate no faster than a_ref; the path's
    # own course rate passes unchanged.
    theta_ff = max(lo, min(hi, course_ff))
    p_lo, p_hi = lo - theta_ff, hi - theta_ff
    if bounds is not None and pull_prev is not None and h > 0.0:
        step = h * bounds.reference_accel
        if gx * gx + gy * gy < eps * eps:
            step /= max(abs(slope), 1.0)
        a_lo, a_hi = max(p_lo, pull_prev - step), min(p_hi, pull_prev + step)
        p_lo, p_hi = (a_lo, a_hi) if a_lo <= a_hi else (p_lo, p_hi)
    pull = max(p_lo, min(p_hi, pull))
    theta_d = theta_ff + pull
    gamma_d = rates(theta_d)
    gamma_ff = rates(theta_ff)
    w_d = a0 + a1 * theta_d
    return CrabReference(wrap_angle(theta - gamma), w * cg, w * sg, theta_d - gamma_d,
                         w_d * cg - w * sg * gamma_d, w_d * sg + w * cg * gamma_d, wx, wy,
                         theta_d - beta_d, gamma_d - (beta_d - ref.r), theta_ff - gamma_ff,
                         pull, sector)


def path_normal(ref) -> tuple:
    """Return the unit normal to the left of the path's velocity, or None where it stops."""
    c, s = math.cos(ref.psi), math.sin(ref.psi)
    px, py = c * ref.u - s * ref.v, s * ref.u + c * ref.v
    speed = math.hypot(px, py)
    if speed < 1e-6:
        return None
    return -py / speed, px / speed


def approach_scale(g: RobustGains, kap: float, ex: float, ey: float, ref) -> tuple:
    """Return (s, a, b): alpha = -kappa s R^T X_e with |alpha| < approach, s'/s = a X.X' + b.

    s = 1 / sqrt(1 + (kappa |X_e| / approach)^2), approach = max(approach_speed,
    approach_ratio |U_r|) (the reference's speed), so that a large position error is closed
    at the approach speed; a and b give the exact rate of s from X_e . X_e' and approach'.
    """
    speed = math.hypot(ref.u, ref.v)
    approach, rate = g.approach_speed, 0.0
    if g.approach_ratio * speed > approach:
        approach = g.approach_ratio * speed
        rate = g.approach_ratio * (ref.u * ref.du + ref.v * ref.dv) / speed
    q = kap / approach
    e2 = ex * ex + ey * ey
    s = 1.0 / math.sqrt(1.0 + q * q * e2)
    return s, -s * s * q * q, s * s * q * q * e2 * rate / approach


def robust_law(p: ShipParams, g: RobustGains, limits: ActuatorLimits, x, y, psi, u, v, r, ref,
               crab: CrabReference, dr_c: float, est: EstimatorState,
               bounds: YawBounds = YawBounds(math.inf, math.inf),
               yaw_first: bool = False) -> Command:
    """Return the command of the law (section 3) for a state, crab reference and estimates.

    Pure: est.integrating says whether iota' = k_i X_e enters the derivatives of alpha.
    yaw_first (the yaw moment was saturated at the last command): the surge force may hold
    the speed through the water or slow the ship, not speed it up.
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
    # alpha = -kappa s (R^T X_e) (the sway part weighted by w_v), with its exact rate:
    # (R^T X_e)' = U_e + R^T lambda - r S R^T X_e, s' = s_rate s (X_e . X_e').
    sc, s_a, s_b = approach_scale(g, kap, ex, ey, ref)
    ks, wv = kap * sc, g.sway_position_weight
    grow = s_a * (ex * (u_e + rl1) + ey * (v_e + rl2)) + s_b  # s'/s
    a_u, a_v = -ks * ex, -wv * ks * ey
    a_u_d = -ks * (u_e + rl1) + r * (-ks * ey) + grow * a_u
    a_v_d = wv * (-ks * (v_e + rl2) - r * (-ks * ex)) + grow * a_v
    # With a yaw-moment limit the surge correction counts as far as the bow points along the
    # crab heading: f = max(cos(psi_e), 0)^2 (no speeding up, or braking, while turning
    # round: speed costs this hull turning authority, N(u)).
    align = g.align_surge and math.isfinite(limits.tau_r_max)
    cos_e = max(math.cos(psi_e), 0.0) if align else 1.0
    f = cos_e * cos_e
    f_d = -2.0 * cos_e * math.sin(psi_e) * r_e if align else 0.0
    a_u, a_u_d = f * a_u, f * a_u_d + f_d * a_u
    if crab.u + a_u < -g.astern_speed:  # no faster astern than astern_speed
        a_u, a_u_d = -g.astern_speed - crab.u, -crab.du
    z_u, z_v = u_e - a_u, v_e - a_v
    f_u = mu * z_v * crab.r - g.c4 * z_u * z_v * z_v
    tau1 = a_u_d - g.c1 * z_u - f * sc * ex + f_u  # the cross term scaled like alpha_u
    tau_u = p.m11 * (tau1 + crab.du) - p.m22 * vr * r + p.d11 * ur - est.bias_u
    if yaw_first:
        tau_u = min(tau_u, max(0.0, p.d11 * ur - p.m22 * vr * r - est.bias_u))
    tau_u_applied = max(-limits.tau_u_max, min(limits.tau_u_max, tau_u))

    dr22 = p.d22 / p.m22
    delta_v = (-mu * a_u * crab.r - dr22 * v_e - crab.dv - mu * crab.u * crab.r
               - dr22 * crab.v + est.bias_v / p.m22 - a_v_d)
    sigma = psi_e - g.kv * mu * ur * z_v
    a_r = -g.cr * sigma
    z_v_d = -mu * ur * r_e - mu * z_u * crab.r + delta_v
    ur_d = (p.m22 * vr * r - p.d11 * ur + tau_u_applied + est.bias_u) / p.m11
    a_r_d = -g.cr * (r_e - g.kv * mu * (ur_d * z_v + ur * z_v_d))
    # The yaw rate asked for, r_d = r_c + alpha_r, kept below the yaw-rate bound (soft), and
    # the yaw acceleration asked for, below the acceleration bound.
    r_d, slope = soft_clip(crab.r + a_r, COMMAND_SHARE * bounds.rate, bounds.reference_rate)
    z_r = r - r_d
    r_dd = soft_clip(slope * (dr_c + a_r_d - sigma) - g.c * z_r, COMMAND_SHARE * bounds.accel,
                     REFERENCE_RATE_SHARE * bounds.accel)[0]
    tau_r = p.m33 * r_dd - (p.m11 - p.m22) * ur * vr + p.d33 * r - est.bias_r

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


def predict(p: ShipParams, state: tuple, tau_u: float, tau_r: float, bias: tuple,
            current: tuple, h: float) -> tuple:
    """Return the filter's prediction of (x, y, psi, u, v, r) after h (Heun's method).

    The model over ground M nu' = tau + g(nu, psi; V_hat) + b_hat with the command held.
    """
    psi, u, v, r = state[2:]

    def rates(psi_, u_, v_, r_):
        g = lumped_force(p, psi_, u_, v_, r_, *current)
        return (*kinematics(math.cos(psi_), math.sin(psi_), u_, v_), r_,
                (tau_u + g[0] + bias[0]) / p.m11, (g[1] + bias[1]) / p.m22,
                (tau_r + g[2] + bias[2]) / p.m33)

    k0 = rates(psi, u, v, r)
    e = [a + h * b for a, b in zip(state, k0)]
    k1 = rates(*e[2:])
    return tuple(a + 0.5 * h * (b0 + b1) for a, b0, b1 in zip(state, k0, k1))


class _Previous(NamedTuple):
    """What compute() keeps of its last call for the next one."""

    t: float  # the reference time [s]
    tau_u: float  # the command after the limits, as the allocation achieves it [N]
    tau_r: float  # [N m]
    saturated: bool  # a limit clipped the command, or the allocation could not make it
    rc_off: float  # r_ff - r_r, whose backward difference is the crab's yaw acceleration
    yaw_saturated: bool  # the raw yaw demand was beyond tau_r_max (yaw first)


def _share(bandwidth: float, h: float) -> float:
    """Return the correction share 1 - exp(-bandwidth h) of a filter step (1 for .inf)."""
    return 1.0 if math.isinf(bandwidth) else -math.expm1(-bandwidth * h)


class RobustController:
    """The robust tracking law: measured state and reference in, (tau_u, tau_r) out.

    Same interface as :class:`ship_controller.backstepping.BacksteppingController`; it keeps
    the estimator's state between calls, advanced by the elapsed time of the references (or
    dt, the control period, when that is not usable). :attr:`estimate` is the state after
    the last call, :attr:`crab` the crab reference it used, :attr:`bounds` the yaw bounds it
    kept (at the speed of that call). allocator (a :class:`ship_core.allocation.Allocator`
    of the vessel's thrusters, or None): the estimator and the anti-windup take the wrench it
    achieves for the command after the limits, and its saturation, instead of the command.
    """

    def __init__(self, params: ShipParams, gains: RobustGains = RobustGains(),
                 limits: ActuatorLimits = ActuatorLimits(), dt: float = 0.02,
                 initial: EstimatorState = ZERO_ESTIMATE, allocator=None):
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
        self.bounds = yaw_bounds(params, gains, limits)
        self.estimate = initial
        self.crab: Optional[CrabReference] = None
        self._last: Optional[_Previous] = None
        self.allocator = allocator

    def compute(self, x, y, psi, u, v, r, ref) -> Command:
        """Return the command for ship state (x, y, psi, u, v, r) tracking reference ref.

        Advances the estimator by the time since the previous call first.
        """
        p, g, est, last = self.p, self.g, self.estimate, self._last
        bu, bv, br = est.bias_u, est.bias_v, est.bias_r
        vx, vy = est.current_x, est.current_y
        ix, iy = est.integral_x, est.integral_y
        d_theta, d_gamma = est.course_offset, est.sideslip_offset
        if last is None:
            h = 0.0
            filtered = (x, y, wrap_angle(psi), u, v, r)  # the filter starts at the sample
            if vx or vy:  # a given current estimate: start the crab course on W's course
                cr_, sr_ = math.cos(ref.psi), math.sin(ref.psi)
                p1x, p1y = cr_ * ref.u - sr_ * ref.v, sr_ * ref.u + cr_ * ref.v
                d_theta = wrap_angle(math.atan2(p1y - vy, p1x - vx) - math.atan2(p1y, p1x))
        else:
            h = ref.t - last.t
            if not 0.0 < h <= MAX_GAP_PERIODS * self.dt:
                h = self.dt
            state0 = (est.filter_x, est.filter_y, est.filter_yaw, est.filter_u, est.filter_v,
                      est.filter_r)
            pred = predict(p, state0, last.tau_u, last.tau_r, (bu, bv, br), (vx, vy), h)
            a_v, a_p = _share(g.velocity_filter, h), _share(g.pose_filter, h)
            innov = (u - pred[3], v - pred[4], r - pred[5])
            filtered = (pred[0] + a_p * (x - pred[0]), pred[1] + a_p * (y - pred[1]),
                        wrap_angle(pred[2] + a_p * wrap_angle(psi - pred[2])),
                        *(q + a_v * i for q, i in zip(pred[3:], innov)))
            # The force observer: b_hat' = L l_v M (nu - nu_pred), l_v = a_v / h the
            # velocity filter's rate (without a filter: b_hat_k += L M (nu_k - nu_pred)).
            lu, lr = g.observer_gain * a_v, g.observer_gain_r * a_v
            bu += lu * p.m11 * innov[0]
            bv += lu * p.m22 * innov[1]
            br += lr * p.m33 * innov[2]
            # Move a share of the sway force into the current estimate (across the hull:
            # a sway force needs a crab angle, a surge force thrust).
            share = h * g.current_gain
            psi_f, r_f = filtered[2], filtered[5]
            dcv = share * bv / p.d22
            bu -= (p.m11 - p.m22) * r_f * dcv  # the surge force of that current change
            bv -= share * bv
            vx -= math.sin(psi_f) * dcv
            vy += math.cos(psi_f) * dcv
            speed = math.hypot(vx, vy)
            if speed > g.current_max:
                vx, vy = vx * g.current_max / speed, vy * g.current_max / speed
            if self.crab is not None:  # explicit Euler on the crab offsets
                d_theta = wrap_angle(d_theta + h * self.crab.course_offset_d)
                d_gamma += h * self.crab.sideslip_offset_d
        fx, fy, fpsi, fu, fv, fr = filtered
        x_e, y_e = fx - ref.x, fy - ref.y
        normal = path_normal(ref) if g.ki > 0.0 else None
        integrating = (normal is not None and math.hypot(x_e, y_e) < g.integral_radius
                       and not (last is not None and last.saturated))
        if normal is not None:  # iota = I n, I' = k_i (X_e . n): n the path's left normal
            # I from the last iota = I n_last: its length, signed along this sample's n
            level = math.copysign(math.hypot(ix, iy), ix * normal[0] + iy * normal[1])
            if integrating and h > 0.0:
                level += h * g.ki * (x_e * normal[0] + y_e * normal[1])
                level = max(-g.integral_max, min(g.integral_max, level))
            ix, iy = level * normal[0], level * normal[1]
        c, s = math.cos(fpsi), math.sin(fpsi)
        self.bounds = yaw_bounds(p, g, self.limits, fu - (c * vx + s * vy))
        crab = crab_reference(p, g, ref, vx, vy, d_theta, d_gamma, x_e, y_e, ix, iy,
                              self.bounds,
                              self.crab.course_pull if self.crab is not None else None, h)
        rc_off = crab.r_ff - ref.r
        extra = (rc_off - last.rc_off) / h if last is not None and h > 0.0 else 0.0
        a_ref = self.bounds.reference_accel  # the crab's addition to the planner's yaw accel.
        dr_c = ref.dr + max(-a_ref, min(a_ref, extra))
        new = EstimatorState(vx, vy, bu, bv, br, ix, iy, d_theta, d_gamma, *filtered,
                             integrating)
        yaw_first = last is not None and last.yaw_saturated
        cmd = robust_law(p, g, self.limits, *filtered, ref, crab, dr_c, new, self.bounds,
                         yaw_first)
        # Commit only now: a call that raised leaves the state as it was.
        self.estimate, self.crab = new, crab
        tau_u, tau_r, saturated = cmd.tau_u, cmd.tau_r, cmd.saturated
        if self.allocator is not None:  # what the thrusters are asked to make
            made = self.allocator.allocate(tau_u, tau_r)
            tau_u, tau_r, saturated = made.surge, made.yaw, saturated or made.saturated
        self._last = _Previous(ref.t, tau_u, tau_r, saturated, rc_off,
                               abs(cmd.diag.tau_r) > self.limits.tau_r_max)
        return cmd

    def safe_compute(self, x, y, psi, u, v, r, ref) -> Outcome:
        """Return the command to send (backstepping.safe; a raising call changes no state)."""
        return safe(self.compute, x, y, psi, u, v, r, ref)
