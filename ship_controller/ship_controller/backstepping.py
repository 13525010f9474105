"""Backstepping tracking control law of the paper, eq. (21)-(52), with its printed slips fixed.

Notation: kappa = k + k1 (K = k I, K1 = k1 I in (30)), mu = m11 / m22, R = R(psi) of (23),
X_e = (x_e, y_e) in odom, U_e = (u_e, v_e) in the body frame, psi_e = wrap(psi - psi_r).

    lambda  = (R(psi) - R(psi_r)) U_r                                    (22), (24)
    alpha   = (alpha_u, alpha_v) = -kappa R^T X_e                        (30)
    z_u, z_v = U_e - alpha                                               (32)
    f_u     = mu z_v r_r - c4 z_u z_v^2                                  (52)
    tau_1   = alpha_u' - c1 z_u - (R^T X_e)_1 + f_u                      (36)
    delta_v = -mu alpha_u r_r - (d22/m22) v_e - v_r' - mu u_r r_r
              - (d22/m22) v_r - alpha_v'                                 (41)
    alpha_r = -c_r (psi_e - mu u z_v),   z_r = r_e - alpha_r             (44)
    tau_3   = alpha_r' - (psi_e - mu u z_v) - c z_r                      (51)

so that, with u_e' = tau_1 and r_e' = tau_3 (eq. (25)), the closed loop is (38)/(48):
z_u' = -c1 z_u - (R^T X_e)_1 + f_u and z_r' = -c z_r - (psi_e - mu u z_v). The physical inputs
follow from u' = tau_1 + u_r' and r' = tau_3 + r_r' through the model's inverse dynamics
(eq. (26) solved for tau, :func:`ship_core.model.inverse_dynamics`):
tau_u = m11 (tau_1 + u_r') + d11 u - m22 v r, tau_r = m33 (tau_3 + r_r') - (m11 - m22) u v + d33 r.

Exact derivatives of the virtual controls (``derivative='exact'``, the default). With
R' = r R S (S the 90 deg rotation) and X_e' = R U_e + lambda:

    alpha_u' = -kappa u_e - kappa (R^T lambda)_1 + r alpha_v
    alpha_v' = -kappa v_e - kappa (R^T lambda)_2 - r alpha_u
    alpha_r' = -c_r (r_e - mu (u' z_v + u z_v')),  z_v' = -mu u r_e - mu z_u r_r + delta_v

with u' from the model (:func:`ship_core.model.accelerations`) and the surge command just
computed. Every quantity is measured or known, so nothing needs to be dropped.

Deviations from the printed paper (``derivative='printed'`` keeps the printed law):

* (35), (36), (39), (41): the derivative of alpha = -kappa R^T X_e is printed without the
  terms from R' (the ship's rotation): ``+ r alpha_v`` in alpha_u' and ``- r alpha_u`` in
  alpha_v' are missing, so (38) does not hold while the ship turns.
* (47): alpha_r' is printed without ``c_r mu u' z_v`` (it treats u as constant).
* (26): the damping term of tau_1 is printed as ``-(d11/m11) v_r``; expanding u' of (4)
  gives ``-(d11/m11) u_r``. Only the corrected form is implemented (the physical tau_u above
  is derived from (4) directly).
* (42): V3 is printed as V2 + (z_u^2 + psi_e^2)/2; (43) follows only from
  V3 = V2 + (z_v^2 + psi_e^2)/2, which :func:`lyapunov_v4` uses.
* (56)-(57): z_v delta_v is printed with (x_e c - y_e s); alpha_u = -kappa (x_e c + y_e s),
  so the term is mu r_r kappa (x_e cos(psi) + y_e sin(psi)) z_v. This only affects the
  stability bound, not the law.
* (63)-(64): ``V4' <= v V4 + mu`` lacks the minus sign; with V4' <= -2 v V4 + mu the bound
  (64) V4(t) <= V4(0) exp(-2 v t) + mu / (2 v) follows.

What goes to the actuators (:meth:`BacksteppingController.safe_compute`): the law's command,
or zero thrust when the law gave none that is usable: an arithmetic error inside it
(overflow, math domain error, division by zero; :data:`LAW_RAISED`) or a command that is not
finite or beyond ship_core.limits.MAX_EFFORT (:data:`UNSAFE_COMMAND`).
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, Optional

from ship_core.config import param, validate
from ship_core.frames import wrap_angle
from ship_core.limits import ActuatorLimits, implausible_command, plausible_command
from ship_core.model import accelerations, inverse_dynamics, ShipParams

DERIVATIVES = ('exact', 'printed')
#: Why the law gave no usable command (the names the controller node counts them by).
LAW_RAISED = 'law_failed'  # an arithmetic error inside the law
UNSAFE_COMMAND = 'unsafe_command'  # a command not finite or beyond MAX_EFFORT


@dataclass(frozen=True)
class Gains:
    """Control gains; defaults are the paper's (section 4)."""

    k: float = param(0.03, 'position gain k (K = k I)', '1/s', gt=0.0)
    k1: float = param(0.01, 'position gain k1 (K1 = k1 I)', '1/s', ge=0.0)
    c1: float = param(10.0, 'surge error gain c1', '1/s', gt=0.0)
    cr: float = param(3.0, 'heading gain c_r', '1/s', gt=0.0)
    c: float = param(10.0, 'yaw-rate error gain c', '1/s', gt=0.0)
    c4: float = param(1.0, 'cross-term gain c4 of f_u (52)', 's/m^2', ge=0.0)
    derivative: str = param('exact', 'derivatives of the virtual controls: exact or as '
                            'printed in the paper', choices=DERIVATIVES)

    def __post_init__(self):
        validate(self)


class Diagnostics(NamedTuple):
    """Error states, virtual controls and their derivatives at one control step."""

    x_e: float
    y_e: float
    psi_e: float
    z_u: float
    z_v: float
    z_r: float
    v4: float
    alpha_u: float
    alpha_v: float
    alpha_r: float
    alpha_u_d: float
    alpha_v_d: float
    alpha_r_d: float
    tau_u: float  # law output before limits [N]
    tau_r: float  # law output before limits [N m]


class Command(NamedTuple):
    """Command to the vessel and why."""

    tau_u: float  # surge force after limits [N]
    tau_r: float  # yaw moment after limits [N m]
    saturated: bool
    diag: Diagnostics


class Outcome(NamedTuple):
    """What safe_compute gives: the command to send, and why it is zero thrust if it is."""

    command: Command
    failure: Optional[str]  # None: the law's own command; else LAW_RAISED or UNSAFE_COMMAND
    why: str  # the failure in words ('' for none)


_NAN = float('nan')
#: Zero thrust for a pair the law raised on: nothing was computed (NaN), tau zero.
ZERO_COMMAND = Command(0.0, 0.0, False, Diagnostics(*(_NAN,) * 13, 0.0, 0.0))


def lyapunov_v4(x_e, y_e, psi_e, z_u, z_v, z_r) -> float:
    """Return V4 = |X_e|^2/2 + z_u^2/2 + (z_v^2 + psi_e^2)/2 + z_r^2/2, eq. (49), (42) fixed."""
    return 0.5 * (x_e * x_e + y_e * y_e + z_u * z_u + z_v * z_v + psi_e * psi_e + z_r * z_r)


class BacksteppingController:
    """The tracking controller: measured state and reference in, (tau_u, tau_r) out."""

    def __init__(self, params: ShipParams, gains: Gains = Gains(),
                 limits: ActuatorLimits = ActuatorLimits()):
        self.p = params
        self.g = gains
        self.limits = limits
        self.exact = gains.derivative == 'exact'

    def compute(self, x, y, psi, u, v, r, ref) -> Command:
        """Return the command for ship state (x, y, psi, u, v, r) tracking reference ref.

        ref has the fields of :class:`ship_core.reference.Reference` (x, y, psi, u, v, r,
        du, dv, dr); psi may be wrapped or not.
        """
        p, g = self.p, self.g
        mu = p.m11 / p.m22
        kap = g.k + g.k1
        c, s = math.cos(psi), math.sin(psi)
        cr_, sr_ = math.cos(ref.psi), math.sin(ref.psi)
        x_e, y_e = x - ref.x, y - ref.y
        psi_e = wrap_angle(psi - ref.psi)
        u_e, v_e, r_e = u - ref.u, v - ref.v, r - ref.r
        ex, ey = c * x_e + s * y_e, -s * x_e + c * y_e  # R^T X_e
        l1 = (c - cr_) * ref.u - (s - sr_) * ref.v  # lambda, (24)
        l2 = (s - sr_) * ref.u + (c - cr_) * ref.v
        rl1, rl2 = c * l1 + s * l2, -s * l1 + c * l2  # R^T lambda
        a_u, a_v = -kap * ex, -kap * ey
        a_u_d = -kap * u_e - kap * rl1
        a_v_d = -kap * v_e - kap * rl2
        if self.exact:
            a_u_d += r * a_v
            a_v_d -= r * a_u
        z_u, z_v = u_e - a_u, v_e - a_v
        f_u = mu * z_v * ref.r - g.c4 * z_u * z_v * z_v
        tau1 = a_u_d - g.c1 * z_u - ex + f_u
        tau_u = inverse_dynamics(p, u, v, r, tau1 + ref.du, 0.0)[0]
        tau_u_applied = max(-self.limits.tau_u_max, min(self.limits.tau_u_max, tau_u))

        dr22 = p.d22 / p.m22
        delta_v = (-mu * a_u * ref.r - dr22 * v_e - ref.dv - mu * ref.u * ref.r - dr22 * ref.v
                   - a_v_d)
        sigma = psi_e - mu * u * z_v
        a_r = -g.cr * sigma
        z_r = r_e - a_r
        z_v_d = -mu * u * r_e - mu * z_u * ref.r + delta_v
        sigma_d = r_e - mu * u * z_v_d
        if self.exact:
            u_d = accelerations(p, u, v, r, tau_u_applied, 0.0)[0]
            sigma_d -= mu * u_d * z_v
        a_r_d = -g.cr * sigma_d
        tau3 = a_r_d - sigma - g.c * z_r
        tau_r = inverse_dynamics(p, u, v, r, 0.0, tau3 + ref.dr)[1]

        tau_u_out, tau_r_out, saturated = self.limits.clip(tau_u, tau_r)
        v4 = lyapunov_v4(x_e, y_e, psi_e, z_u, z_v, z_r)
        diag = Diagnostics(x_e, y_e, psi_e, z_u, z_v, z_r, v4, a_u, a_v, a_r,
                           a_u_d, a_v_d, a_r_d, tau_u, tau_r)
        return Command(tau_u_out, tau_r_out, saturated, diag)

    def safe_compute(self, x, y, psi, u, v, r, ref) -> Outcome:
        """Return the command to send for the state and reference (see :func:`safe`)."""
        return safe(self.compute, x, y, psi, u, v, r, ref)


def safe(compute, x, y, psi, u, v, r, ref) -> Outcome:
    """Return the command a law's compute() gives, if usable: what every law's node sends.

    Zero thrust instead when compute() raises an arithmetic error (ZERO_COMMAND: nothing
    computed; failure LAW_RAISED) or its command is not finite or beyond MAX_EFFORT (its
    diagnostics kept; failure UNSAFE_COMMAND).
    """
    try:
        c = compute(x, y, psi, u, v, r, ref)
    except (ArithmeticError, ValueError) as exc:  # overflow, math domain error, 1 / 0
        return Outcome(ZERO_COMMAND, LAW_RAISED, f'{type(exc).__name__}: {exc}')
    if plausible_command(c.tau_u, c.tau_r):
        return Outcome(c, None, '')
    return Outcome(c._replace(tau_u=0.0, tau_r=0.0), UNSAFE_COMMAND,
                   f'the law gave ({c.tau_u}, {c.tau_r}): '
                   f'{implausible_command(c.tau_u, c.tau_r)}')
