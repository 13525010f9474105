"""The simulated ship: its hull model plus disturbances, integrated with fixed-step RK4.

The hull is a :class:`ship_core.manoeuvring.ManoeuvringModel` (coupled mass, nonlinear and
cross-flow damping); the paper's :class:`ship_core.model.ShipParams` is its special case,
eq. (4), and is accepted as it is.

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
* random variation of the current: a first-order Gauss-Markov process on each odom-frame
  component (``current.variation``), sampled by :mod:`ship_plant.environment`;
* wind (:class:`Wind`): mean speed plus Gauss-Markov gusts, blowing towards ``direction``. The
  relative wind in base_link is (u_w, v_w) = R(psi)^T V_w - (u, v), V = |(u_w, v_w)|, and
  the wind load is X = c_x V u_w, Y = c_y V v_w, N = 2 c_n u_w v_w (the classic
  V^2 cos(g), V^2 sin(g), V^2 sin(2 g) shapes of the relative wind angle g);
* a slowly varying wave-drift force (:class:`WaveDrift`): mean magnitude plus a Gauss-Markov
  variation, pushing towards ``direction`` in the odom frame (second-order drift forces of
  irregular waves vary over tens of seconds).

The random processes are sampled once per control period and interpolated linearly inside
it (so the current and its derivative in nu_c_dot stay consistent within a step); the same
seed gives the same sample path (:class:`ship_plant.environment.Environment`).

The actuators (:class:`ActuatorLimits`): a command is delayed by ``delay`` (a whole number of
control periods; zero thrust before the first one arrives), clipped to the limits, then
rate-limited (the applied force moves towards the command by at most ``tau_u_rate_max`` *
period per step), and held for the period.

Divergence: the model holds for a surface ship, so a state that is not finite or beyond the
plausibility bounds of :mod:`ship_core.limits` ends a simulation. :meth:`Plant.divergence`
names the variable, its value and the time; :meth:`Plant.step` raises :class:`Diverged`
(naming the same) instead of an arithmetic error when a step's integration overflows (a
stage state that is not finite, e.g. cos of an infinite heading).
"""

from collections import deque
from dataclasses import dataclass
import math

from ship_core.allocation import AllocationConfig
from ship_core.config import param, validate
from ship_core.limits import ActuatorLimits, implausible_state, plausible_state
from ship_core.manoeuvring import ManoeuvringModel
from ship_core.model import kinematics, ShipParams
from ship_core.thrusters import Thrusters
from ship_plant.thruster_dynamics import SimulatedThrusters


@dataclass(frozen=True)
class GaussMarkov:
    """A first-order Gauss-Markov process: x_dot = -x / tau + w, stationary std sigma."""

    sigma: float = param(0.0, 'stationary standard deviation (0: off), in the unit of the '
                         'quantity it varies', ge=0.0)
    tau: float = param(60.0, 'correlation time', 's', gt=0.0)

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class Current:
    """Ocean current in the odom frame: speed(t) = speed + amplitude sin(2 pi t / period)."""

    speed: float = param(0.0, 'mean current speed', 'm/s', ge=0.0, le=10.0)
    direction: float = param(0.0, 'direction the current flows towards, from +x to +y',
                             'rad', ge=-2 * math.pi, le=2 * math.pi)
    amplitude: float = param(0.0, 'amplitude of the slow sinusoidal speed variation', 'm/s',
                             ge=0.0, le=10.0)
    period: float = param(600.0, 'period of the speed variation', 's', gt=0.0)
    variation: GaussMarkov = param(GaussMarkov(), 'random variation of each odom-frame '
                                   'component [m/s]')

    def __post_init__(self):
        validate(self)

    @property
    def active(self) -> bool:
        """Tell whether there is any current at all."""
        return self.speed != 0.0 or self.amplitude != 0.0 or self.variation.sigma != 0.0

    def at(self, t: float) -> tuple:
        """Return (Vx, Vy, Vx_dot, Vy_dot) in the odom frame at time t."""
        w = 2.0 * math.pi / self.period
        speed = self.speed + self.amplitude * math.sin(w * t)
        speed_dot = self.amplitude * w * math.cos(w * t)
        c, s = math.cos(self.direction), math.sin(self.direction)
        return speed * c, speed * s, speed_dot * c, speed_dot * s


@dataclass(frozen=True)
class Wind:
    """Wind over ground: speed (mean plus gusts) blowing towards direction."""

    speed: float = param(0.0, 'mean wind speed', 'm/s', ge=0.0, le=100.0)
    direction: float = param(0.0, 'direction the wind blows towards, from +x to +y', 'rad',
                             ge=-2 * math.pi, le=2 * math.pi)
    gust: GaussMarkov = param(GaussMarkov(tau=5.0), 'gusts: variation of the speed [m/s]')
    c_x: float = param(0.04, 'surge load coefficient X = c_x V u_w', 'N s^2/m^2', ge=0.0)
    c_y: float = param(0.08, 'sway load coefficient Y = c_y V v_w', 'N s^2/m^2', ge=0.0)
    c_n: float = param(0.01, 'yaw load coefficient N = 2 c_n u_w v_w', 'N s^2/m', ge=-10.0,
                       le=10.0)

    def __post_init__(self):
        validate(self)

    @property
    def active(self) -> bool:
        """Tell whether there is any wind."""
        return self.speed != 0.0 or self.gust.sigma != 0.0


@dataclass(frozen=True)
class WaveDrift:
    """Slowly varying wave-drift force in the odom frame."""

    force: float = param(0.0, 'mean drift force', 'N', ge=0.0)
    direction: float = param(0.0, 'direction the force pushes towards, from +x to +y', 'rad',
                             ge=-2 * math.pi, le=2 * math.pi)
    variation: GaussMarkov = param(GaussMarkov(tau=30.0), 'slow variation of the magnitude '
                                   '[N]')

    def __post_init__(self):
        validate(self)

    @property
    def active(self) -> bool:
        """Tell whether there is any drift force."""
        return self.force != 0.0 or self.variation.sigma != 0.0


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
    wind: Wind = param(Wind(), 'wind')
    wave_drift: WaveDrift = param(WaveDrift(), 'slowly varying wave-drift force')

    def __post_init__(self):
        validate(self)


def hull_model(params) -> ManoeuvringModel:
    """Return the plant's hull model: a ManoeuvringModel as given, a ShipParams as eq. (4)."""
    return ManoeuvringModel.of(params) if isinstance(params, ShipParams) else params


def make_derivative(params, disturbance: Disturbance):
    """Return f(t, state, tau_u, tau_r, seg) -> state_dot for state (x, y, psi, u, v, r).

    params: the hull (:func:`hull_model`).

    seg is the environment's segment of the current step (None without random processes):
    (t_k, current variation Vx, Vy and their rates, gust speed and rate, drift variation and
    rate), see :meth:`ship_plant.environment.Environment.segment`.
    """
    accelerations, p = hull_model(params).accelerations
    d = disturbance
    cur = d.current if d.current.active else None
    wind = d.wind if d.wind.active else None
    wave = d.wave_drift if d.wave_drift.active else None
    fx, fy, mz, du_drag, dv_drag = d.force_x, d.force_y, d.moment_z, d.drag_u, d.drag_v
    cos, sin, hypot = math.cos, math.sin, math.hypot
    if wind is not None:
        wc, ws = cos(wind.direction), sin(wind.direction)
    if wave is not None:
        dc, ds = cos(wave.direction), sin(wave.direction)

    def f(t, s, tau_u, tau_r, seg=None, tau_v=0.0):
        _, _, psi, u, v, r = s
        c, sn = cos(psi), sin(psi)
        bx, by, bn = fx, fy, mz
        if cur is None:
            ur, vr = u, v
        else:
            vx, vy, ax, ay = cur.at(t)
            if seg is not None:
                dt = t - seg[0]
                vx += seg[1] + seg[3] * dt
                vy += seg[2] + seg[4] * dt
                ax += seg[3]
                ay += seg[4]
            uc, vc = c * vx + sn * vy, -sn * vx + c * vy
            ur, vr = u - uc, v - vc
        if wind is not None:
            speed = wind.speed + (seg[5] + seg[6] * (t - seg[0]) if seg is not None else 0.0)
            uw = speed * (c * wc + sn * ws) - u
            vw = speed * (-sn * wc + c * ws) - v
            vrel = hypot(uw, vw)
            bx += wind.c_x * vrel * uw
            by += wind.c_y * vrel * vw
            bn += 2.0 * wind.c_n * uw * vw
        if wave is not None:
            force = wave.force + (seg[7] + seg[8] * (t - seg[0]) if seg is not None else 0.0)
            bx += force * (c * dc + sn * ds)
            by += force * (-sn * dc + c * ds)
        a_u, a_v, a_r = accelerations(p, ur, vr, r, tau_u + bx - du_drag * ur, tau_r + bn,
                                      by - dv_drag * vr + tau_v)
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


class Diverged(ArithmeticError):
    """The simulated ship's state left the plausibility bounds; the message names how."""


def diverged_at(t: float, why: str) -> str:
    """Return the one line that reports a divergence at time t [s] (why: which variable)."""
    return f'the simulated ship diverged at t = {t:g} s: {why}'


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

    def __init__(self, params, initial: ShipState, period: float,
                 substeps: int = 1, disturbance: Disturbance = Disturbance(),
                 limits: ActuatorLimits = ActuatorLimits(), t0: float = 0.0, seed: int = 0,
                 thrusters: Thrusters = Thrusters(),
                 allocation: AllocationConfig = AllocationConfig()):
        from ship_plant.environment import Environment
        if not (period > 0.0 and math.isfinite(period)):
            raise ValueError(f'period must be a positive number of seconds, got {period!r}')
        if substeps < 1:
            raise ValueError(f'substeps must be >= 1, got {substeps!r}')
        self.f = make_derivative(params, disturbance)
        self.disturbance = disturbance
        self.env = Environment(disturbance, period, seed, t0)
        if not self.env.active:
            self.env = None
        self.limits = limits
        delay = limits.delay / period
        if abs(delay - round(delay)) > 1e-6:
            raise ValueError(f'limits.delay: {limits.delay:g} s is not a whole number of '
                             f'periods of {period:g} s')
        self.pipeline = deque([(0.0, 0.0)] * int(round(delay)))
        self.applied = (0.0, 0.0)  # what the actuators delivered in the last period
        # With thrusters, the wrench is allocated and made by them (thruster_dynamics).
        self.thrusters = (SimulatedThrusters(thrusters, allocation, period)
                          if thrusters.count else None)
        self.sway_force = 0.0  # the thrusters' sway force of the last period [N]
        self.period = period
        self.substeps = substeps
        self.t0 = t0
        self.k = 0  # number of periods integrated so far: t = t0 + k * period
        self.state = initial.as_tuple()

    @property
    def t(self) -> float:
        """Return the time of the current state."""
        return self.t0 + self.k * self.period

    def water_and_air(self) -> tuple:
        """Return the current and the wind at the current state's time, in the odom frame.

        ((Vx, Vy) of the water over ground or None, (Wx, Wy) of the air over ground or None)
        [m/s]: the values eq. (4)'s disturbance terms use at t_k, None for a disturbance that
        is off. What the plant's ``environment/*`` topics publish.
        """
        d = self.disturbance
        var = self.env.values if self.env is not None else (0.0, 0.0, 0.0, 0.0)
        water = air = None
        if d.current.active:
            vx, vy, _, _ = d.current.at(self.t)
            water = (vx + var[0], vy + var[1])
        if d.wind.active:
            speed = d.wind.speed + var[2]
            air = (speed * math.cos(d.wind.direction), speed * math.sin(d.wind.direction))
        return water, air

    def water_velocity(self) -> tuple:
        """Return the ship's (u, v, r) through the water now [m/s, m/s, rad/s] (base_link)."""
        _, _, psi, u, v, r = self.state
        water, _ = self.water_and_air()
        if water is None:
            return u, v, r
        c, s = math.cos(psi), math.sin(psi)
        return u - (c * water[0] + s * water[1]), v - (-s * water[0] + c * water[1]), r

    def step(self, tau_u: float, tau_r: float) -> tuple:
        """Apply (tau_u, tau_r) for one period; return the applied (tau_u, tau_r, saturated).

        Non-finite commands are refused with ValueError and leave the state untouched.
        """
        if not (math.isfinite(tau_u) and math.isfinite(tau_r)):
            raise ValueError(f'non-finite command tau_u={tau_u!r}, tau_r={tau_r!r}')
        tau_u, tau_r, saturated = self.actuate(tau_u, tau_r)
        if self.thrusters is not None:
            flow = self.water_velocity() if self.thrusters.steered else None
            tau_u, self.sway_force, tau_r, allocated = self.thrusters.step(tau_u, tau_r, flow)
            saturated = saturated or allocated
        seg = self.env.segment() if self.env is not None else None
        args = (tau_u, tau_r, seg, self.sway_force)  # no thrusters: no sway force (0)
        h = self.period / self.substeps
        s, t = self.state, self.t
        try:
            for i in range(self.substeps):
                s = rk4_step(self.f, t + i * h, s, h, *args)
        except (ArithmeticError, ValueError) as exc:  # overflow, math domain error
            raise Diverged(self._diagnose(t, h, args, exc)) from None
        self.state = s
        self.k += 1
        return tau_u, tau_r, saturated

    def divergence(self):
        """Return the line naming why the current state is implausible, or None if it is not.

        E.g. 'the simulated ship diverged at t = 1.24 s: u = 1.2e+03 m/s is beyond 100 m/s'.
        """
        if plausible_state(*self.state):
            return None
        why = implausible_state(*self.state)
        if self.k == 0:
            return f'the initial state of the simulated ship is implausible: {why}'
        return diverged_at(self.t, why)

    def _diagnose(self, t: float, h: float, args: tuple, exc: Exception) -> str:
        """Return the line naming the stage state that broke a step from t (replayed)."""
        def checked(ti, si, *rest):
            why = implausible_state(*si)
            if why is not None:
                raise Diverged(diverged_at(ti, f'{why} (inside the RK4 step from t = {t:g} s)'))
            return self.f(ti, si, *rest)

        s = self.state
        try:
            for i in range(self.substeps):
                s = rk4_step(checked, t + i * h, s, h, *args)
        except Diverged as named:
            return str(named)
        except (ArithmeticError, ValueError):
            pass
        return diverged_at(t, f'the RK4 step from this state failed ({exc})')

    def actuate(self, tau_u: float, tau_r: float) -> tuple:
        """Return what the actuators deliver this period: delayed, clipped, rate-limited."""
        lim = self.limits
        if self.pipeline:
            self.pipeline.append((tau_u, tau_r))
            tau_u, tau_r = self.pipeline.popleft()
        tau_u, tau_r, saturated = lim.clip(tau_u, tau_r)
        if lim.tau_u_rate_max != math.inf or lim.tau_r_rate_max != math.inf:
            pu, pr = self.applied
            du, dr = lim.tau_u_rate_max * self.period, lim.tau_r_rate_max * self.period
            tau_u = min(max(tau_u, pu - du), pu + du)
            tau_r = min(max(tau_r, pr - dr), pr + dr)
        self.applied = (tau_u, tau_r)
        return tau_u, tau_r, saturated
