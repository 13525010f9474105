"""The simulated ship: eq. (4) plus disturbances, integrated with fixed-step RK4.

One :meth:`Plant.step` advances one control period with the command held constant
(zero-order hold, as a real actuator sees a command), in ``substeps`` RK4 steps.

Disturbances (all optional, all zero by default):

* extra linear drag ``-drag_u * u_rel`` in surge and ``-drag_v * v_rel`` in sway: the paper's
  robustness test ("drag forces 0.05u and 0.05v", section 4) is drag_u = drag_v = 0.05 kg/s.
  The paper does not print the sign; drag opposes motion, so the force is negative.
* an ocean current V_c(t) in the odom frame, constant or slowly varying in speed
  (speed + amplitude sin(2 pi t / period), flowing towards ``direction``). It acts through the
  relative velocity nu_r = nu - nu_c, nu_c = (R(psi)^T V_c, 0): the hydrodynamic part of eq. (4)
  is written in nu_r (M nu_r_dot + C(nu_r) nu_r + D nu_r = tau, Fossen 2011, property 10.1)
  and nu_dot = nu_r_dot + nu_c_dot with nu_c_dot = (r v_c + (R^T V_c_dot)_1,
  -r u_c + (R^T V_c_dot)_2, 0). The kinematics use the velocity over ground nu.
* a constant body-frame force (force_x, force_y) [N] and yaw moment moment_z [N m].

Actuator saturation, when limits are configured, clips the command before it is applied.
"""

from dataclasses import dataclass
import math

from ship_plant.config import param, validate
from ship_plant.model import accelerations, kinematics, ShipParams


@dataclass(frozen=True)
class Current:
    """Ocean current in the odom frame: speed(t) = speed + amplitude sin(2 pi t / period)."""

    speed: float = param(0.0, 'mean current speed', 'm/s', ge=0.0, le=10.0)
    direction: float = param(0.0, 'direction the current flows towards, from +x to +y',
                             'rad', ge=-2 * math.pi, le=2 * math.pi)
    amplitude: float = param(0.0, 'amplitude of the slow sinusoidal speed variation', 'm/s',
                             ge=0.0, le=10.0)
    period: float = param(600.0, 'period of the speed variation', 's', gt=0.0)

    def __post_init__(self):
        validate(self)

    @property
    def active(self) -> bool:
        """Tell whether there is any current at all."""
        return self.speed != 0.0 or self.amplitude != 0.0

    def at(self, t: float) -> tuple:
        """Return (Vx, Vy, Vx_dot, Vy_dot) in the odom frame at time t."""
        w = 2.0 * math.pi / self.period
        speed = self.speed + self.amplitude * math.sin(w * t)
        speed_dot = self.amplitude * w * math.cos(w * t)
        c, s = math.cos(self.direction), math.sin(self.direction)
        return speed * c, speed * s, speed_dot * c, speed_dot * s


@dataclass(frozen=True)
class Disturbance:
    """Environmental forces on the plant; the controller does not know them."""

    drag_u: float = param(0.0, "extra linear surge drag (the paper's drag test: 0.05)",
                          'kg/s', ge=0.0)
    drag_v: float = param(0.0, "extra linear sway drag (the paper's drag test: 0.05)",
                          'kg/s', ge=0.0)
    current: Current = param(Current(), 'ocean current')
    force_x: float = param(0.0, 'constant body-frame surge force', 'N')
    force_y: float = param(0.0, 'constant body-frame sway force', 'N')
    moment_z: float = param(0.0, 'constant yaw moment', 'N m')

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class ActuatorLimits:
    """Symmetric actuator limits; infinity (the default) means unlimited."""

    tau_u_max: float = param(math.inf, 'largest surge force magnitude (.inf: unlimited)', 'N',
                             gt=0.0, allow_inf=True)
    tau_r_max: float = param(math.inf, 'largest yaw moment magnitude (.inf: unlimited)', 'N m',
                             gt=0.0, allow_inf=True)

    def __post_init__(self):
        validate(self)

    def clip(self, tau_u: float, tau_r: float) -> tuple:
        """Return (tau_u, tau_r, saturated) with each input clipped to its limit."""
        su = abs(tau_u) > self.tau_u_max
        sr = abs(tau_r) > self.tau_r_max
        if su:
            tau_u = math.copysign(self.tau_u_max, tau_u)
        if sr:
            tau_r = math.copysign(self.tau_r_max, tau_r)
        return tau_u, tau_r, su or sr


def make_derivative(params: ShipParams, disturbance: Disturbance):
    """Return f(t, state, tau_u, tau_r) -> state_dot for state (x, y, psi, u, v, r)."""
    p, d = params, disturbance
    cur = d.current if d.current.active else None
    fx, fy, mz, du_drag, dv_drag = d.force_x, d.force_y, d.moment_z, d.drag_u, d.drag_v
    cos, sin = math.cos, math.sin

    def f(t, s, tau_u, tau_r):
        _, _, psi, u, v, r = s
        c, sn = cos(psi), sin(psi)
        if cur is None:
            ur, vr = u, v
        else:
            vx, vy, ax, ay = cur.at(t)
            uc, vc = c * vx + sn * vy, -sn * vx + c * vy
            ur, vr = u - uc, v - vc
        a_u, a_v, a_r = accelerations(p, ur, vr, r, tau_u + fx - du_drag * ur, tau_r + mz,
                                      fy - dv_drag * vr)
        if cur is not None:
            a_u += r * vc + c * ax + sn * ay
            a_v += -r * uc - sn * ax + c * ay
        return (*kinematics(c, sn, u, v), r, a_u, a_v, a_r)

    return f


def rk4_step(f, t: float, s: tuple, h: float, *args) -> tuple:
    """Advance state s (a tuple) from t by h with one classical Runge-Kutta step."""
    k1 = f(t, s, *args)
    k2 = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(s, k1)), *args)
    k3 = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(s, k2)), *args)
    k4 = f(t + h, tuple(a + h * b for a, b in zip(s, k3)), *args)
    h6 = h / 6.0
    return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4))


@dataclass(frozen=True)
class ShipState:
    """Pose in odom and body velocities; psi is continuous (not wrapped)."""

    x: float = param(0.0, 'position along odom +x', 'm')
    y: float = param(0.0, 'position along odom +y', 'm')
    psi: float = param(0.0, 'heading (yaw), counter-clockwise from +x', 'rad')
    u: float = param(0.0, 'surge velocity', 'm/s')
    v: float = param(0.0, 'sway velocity', 'm/s')
    r: float = param(0.0, 'yaw rate', 'rad/s')

    def __post_init__(self):
        validate(self)

    def as_tuple(self) -> tuple:
        """Return (x, y, psi, u, v, r)."""
        return self.x, self.y, self.psi, self.u, self.v, self.r


class Plant:
    """The simulated ship, stepped one control period at a time."""

    def __init__(self, params: ShipParams, initial: ShipState, period: float,
                 substeps: int = 1, disturbance: Disturbance = Disturbance(),
                 limits: ActuatorLimits = ActuatorLimits(), t0: float = 0.0):
        if not (period > 0.0 and math.isfinite(period)):
            raise ValueError(f'period must be a positive number of seconds, got {period!r}')
        if substeps < 1:
            raise ValueError(f'substeps must be >= 1, got {substeps!r}')
        self.f = make_derivative(params, disturbance)
        self.limits = limits
        self.period = period
        self.substeps = substeps
        self.t0 = t0
        self.k = 0  # number of periods integrated so far: t = t0 + k * period
        self.state = initial.as_tuple()

    @property
    def t(self) -> float:
        """Return the time of the current state."""
        return self.t0 + self.k * self.period

    def step(self, tau_u: float, tau_r: float) -> tuple:
        """Apply (tau_u, tau_r) for one period; return the applied (tau_u, tau_r, saturated).

        Non-finite commands are refused with ValueError and leave the state untouched.
        """
        if not (math.isfinite(tau_u) and math.isfinite(tau_r)):
            raise ValueError(f'non-finite command tau_u={tau_u!r}, tau_r={tau_r!r}')
        tau_u, tau_r, saturated = self.limits.clip(tau_u, tau_r)
        h = self.period / self.substeps
        s, t = self.state, self.t
        for i in range(self.substeps):
            s = rk4_step(self.f, t + i * h, s, h, tau_u, tau_r)
        self.state = s
        self.k += 1
        return tau_u, tau_r, saturated
