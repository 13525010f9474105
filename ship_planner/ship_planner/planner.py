"""Feasible reference trajectory and feedforward for the underactuated ship (paper section 3).

Given a path p(t) = (x_r(t), y_r(t)), the reference ship must move along it with its own sway
dynamics, because sway is not actuated. With the path speed v_p and course beta, eq. (5)-(8),

    v_p = |p'|,  beta = atan2(y', x'),
    v_p' = (x' x'' + y' y'') / v_p,      beta' = (x' y'' - y' x'') / v_p^2,
    v_p'' = (|p''|^2 + p'.p''') / v_p - (p'.p'')^2 / v_p^3,
    beta'' = (x' y''' - y' x''') / v_p^2 - 2 (x' y'' - y' x'') (p'.p'') / v_p^4,

the reference body velocity has magnitude v_p (eq. (11)) and makes the sideslip angle
gamma = atan2(v_r, u_r) with it (eq. (10)), so psi_r = beta - gamma (eq. (12)) and

    u_r = v_p cos(gamma),  v_r = v_p sin(gamma),  r_r = beta' - gamma'.

Regular formulation (used by :class:`Planner`). Putting these into the sway equation of (4),
m22 v_r' + d22 v_r + m11 u_r r_r = 0, and solving for gamma' gives one ODE for the internal
dynamics, valid for either sign of v_r and regular through v_r = 0:

    gamma' = [(d22 v_p + m22 v_p') sin(gamma) + m11 v_p beta' cos(gamma)]
             / ((m11 - m22) v_p cos(gamma))

It is singular only where u_r = v_p cos(gamma) = 0 (the ship would not move forward), where
v_p = 0, or if m11 = m22. Linearised about gamma = 0 it is gamma' = -a gamma + (forcing) with
a = (d22 + m22 v_p'/v_p) / (m22 - m11): the internal dynamics are stable exactly when
m22 > m11 and d22 + m22 v_p'/v_p > 0 along the path; :func:`check_feasible` refuses the rest.

Switched formulation (the paper's, :class:`SwitchedPlanner`): the state is u_r, with
v_r = s sqrt(v_p^2 - u_r^2), s = +1 for clockwise (CW) and -1 for counter-clockwise (CCW)
curvature, eq. (14). Then r_r = beta' - s (u_r v_p' - u_r' v_p) / (v_p sqrt(v_p^2 - u_r^2))
(eq. (17)) and

    u_r' = [(m11 - m22) u_r v_p^3]^-1 [ -v_p^3 (m22 v_p v_p' + d22 (v_p^2 - u_r^2))
            + m11 u_r (u_r v_p' v_p^2 - s v_p sqrt(v_p^2 - u_r^2) (x' y'' - x'' y')) ]

Deviation from the paper: (18), the case s = +1, is printed correctly, but (19), the case
s = -1, is printed with the opposite overall sign (every term of its bracket is negated), which
would integrate u_r the wrong way on every CCW arc. The formula above, with s, was derived from
the sway equation and is checked against the regular formulation in
test/test_core_planner.py. The switched form divides by sqrt(v_p^2 - u_r^2) in r_r and is not
Lipschitz there, so it breaks down at every v_r = 0 crossing, where it must switch; the
regular form needs no switching.

Feedforward, eq. (20) corrected (see :func:`ship_core.model.inverse_dynamics`):
u_r' = v_p' cos(gamma) - v_p sin(gamma) gamma', v_r' = v_p' sin(gamma) + v_p cos(gamma) gamma',
r_r' = beta'' - gamma'' with gamma'' the exact derivative of the gamma' expression; the third
path derivatives enter through v_p'' and beta''.

Initial reference state. The paper prints psi_r(0) = 1.3175 rad with u_r(0) = 0.3 m/s,
v_r(0) = 0.03 m/s on the path (65). These velocities satisfy eq. (11) exactly
(0.3^2 + 0.03^2 = v_p(0)^2 = 0.0909 m^2/s^2), and then eq. (12) forces
psi_r(0) = beta(0) - gamma(0) = atan2(0.3, 0.03) - atan2(0.03, 0.3) = 1.37146 rad: the printed
value has two digits swapped. The planner derives psi_r from (u_r, v_r) and the path instead of
taking it as an input. The printed r_r(0) = 0.2 rad/s is consistent: r_r(0) = -gamma'(0) =
0.19998 rad/s.

Numeric failure. A scenario's path and model are checked before the run
(:func:`check_feasible`), but the reference can still become unusable mid-run: u_r reaching
zero, an arithmetic error (overflow, math domain error, division by zero) or a sample that
is not finite or not physically possible (ship_core.reference.plausible_reference, which
every controller applies). :meth:`Planner.reference` and :meth:`Planner.advance` then raise
:class:`PlannerError` naming the time and the value, never anything else.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple

from ship_core.config import ConfigError, param, validate
from ship_core.frames import wrap_angle
from ship_core.limits import all_finite, COMMAND_BOUNDS, STATE_BOUNDS, why_implausible
from ship_core.model import inverse_dynamics, ShipParams
from ship_core.reference import plausible_reference, Reference
from ship_planner.route import round_down, round_up, SETTLING_MARGIN

#: Below this path speed [m/s] the course beta is undefined and the internal dynamics singular.
MIN_PATH_SPEED = 1e-3
#: Below this cos(gamma) the reference surge speed u_r is taken as zero (singular).
MIN_COS_GAMMA = 1e-3


class PlannerError(RuntimeError):
    """The reference cannot be continued (singular, overflowed or not plausible)."""


#: The bounds of plausible_reference per field of a Reference after t (ship_core.limits).
REFERENCE_BOUNDS = (STATE_BOUNDS + (('du', 'm/s^2', None), ('dv', 'm/s^2', None),
                                    ('dr', 'rad/s^2', None)) + COMMAND_BOUNDS)


@dataclass(frozen=True)
class ReferenceInitial:
    """Initial reference body velocities, or the sway equilibrium of the path's start."""

    equilibrium: bool = param(False, 'start in sway equilibrium (gamma rate 0); ignores u_r, v_r')
    u_r: float = param(0.3, 'initial reference surge velocity u_r(0)', 'm/s', gt=0.0)
    v_r: float = param(0.03, 'initial reference sway velocity v_r(0); u_r^2 + v_r^2 must '
                       'equal v_p(0)^2, eq. (11)', 'm/s')

    def __post_init__(self):
        validate(self)


class PathKinematics(NamedTuple):
    """Position, speed v_p and course beta of the path with their derivatives (5)-(8)."""

    x: float
    y: float
    vp: float
    vp_d: float
    vp_dd: float
    beta: float
    beta_d: float
    beta_dd: float
    cross: float  # x' y'' - y' x'' [m^2/s^3]


def path_kinematics(path, t: float) -> PathKinematics:
    """Return v_p, beta and their first and second derivatives at t, eq. (5)-(8)."""
    x, xd, xdd, xddd, y, yd, ydd, yddd = path.derivatives(t)
    v2 = xd * xd + yd * yd
    vp = math.sqrt(v2)
    dot = xd * xdd + yd * ydd
    cross = xd * ydd - yd * xdd
    vp_d = dot / vp
    vp_dd = (xdd * xdd + ydd * ydd + xd * xddd + yd * yddd) / vp - dot * dot / (vp * v2)
    beta_d = cross / v2
    beta_dd = (xd * yddd - yd * xddd) / v2 - 2.0 * cross * dot / (v2 * v2)
    return PathKinematics(x, y, vp, vp_d, vp_dd, math.atan2(yd, xd), beta_d, beta_dd, cross)


#: Most poses of reference_path: a longer run gets them further apart than path_spacing.
MAX_PATH_POSES = 2000


def sample_path(path, duration: float, spacing: float) -> list:
    """Return [(t, x, y, course beta)] of the path every spacing seconds over [0, duration].

    What the planner publishes once per run as ``reference_path``: the path the reference
    follows, its orientation the direction of travel (the reference's heading differs from it
    by the sideslip; it is on ``reference``). The last sample is at duration. The spacing
    grows to duration / MAX_PATH_POSES for a long run, so that the message stays small.
    """
    spacing = max(spacing, duration / MAX_PATH_POSES)
    n = max(1, int(math.ceil(duration / spacing - 1e-9)))
    out = []
    for i in range(n + 1):
        t = min(i * spacing, duration)
        k = path_kinematics(path, t)
        out.append((t, k.x, k.y, k.beta))
    return out


def gamma_rate(p: ShipParams, k: PathKinematics, gamma: float) -> float:
    """Return gamma' of the regular formulation (see the module docstring)."""
    c = math.cos(gamma)
    num = (p.d22 * k.vp + p.m22 * k.vp_d) * math.sin(gamma) + p.m11 * k.vp * k.beta_d * c
    return num / ((p.m11 - p.m22) * k.vp * c)


def reference_at(p: ShipParams, k: PathKinematics, t: float, gamma: float) -> Reference:
    """Return the full reference (with accelerations and feedforward) for path state k, gamma."""
    s, c = math.sin(gamma), math.cos(gamma)
    if c < MIN_COS_GAMMA:
        raise PlannerError(f'reference surge velocity u_r = v_p cos(gamma) reached zero at '
                           f't = {t:.3f} s (gamma = {gamma:.3f} rad): the sway internal dynamics '
                           f'are singular there; choose a smoother or slower path')
    den = (p.m11 - p.m22) * k.vp * c
    a = p.d22 * k.vp + p.m22 * k.vp_d
    num = a * s + p.m11 * k.vp * k.beta_d * c
    g_d = num / den
    num_d = ((p.d22 * k.vp_d + p.m22 * k.vp_dd) * s + a * c * g_d
             + p.m11 * (k.vp_d * k.beta_d + k.vp * k.beta_dd) * c
             - p.m11 * k.vp * k.beta_d * s * g_d)
    den_d = (p.m11 - p.m22) * (k.vp_d * c - k.vp * s * g_d)
    g_dd = (num_d - g_d * den_d) / den
    u, v = k.vp * c, k.vp * s
    r = k.beta_d - g_d
    du = k.vp_d * c - k.vp * s * g_d
    dv = k.vp_d * s + k.vp * c * g_d
    dr = k.beta_dd - g_dd
    tau_u, tau_r = inverse_dynamics(p, u, v, r, du, dr)
    return Reference(t, k.x, k.y, wrap_angle(k.beta - gamma), u, v, r, du, dv, dr, tau_u, tau_r)


def initial_gamma(p: ShipParams, path, t0: float, init: ReferenceInitial) -> float:
    """Return gamma(t0) from the initial reference velocities, checking eq. (11)."""
    k = path_kinematics(path, t0)
    if init.equilibrium:
        # Sway equilibrium gamma' = 0 of the regular formulation.
        return math.atan2(-p.m11 * k.vp * k.beta_d, p.d22 * k.vp + p.m22 * k.vp_d)
    speed = math.hypot(init.u_r, init.v_r)
    if abs(speed - k.vp) > 1e-6 * max(1.0, k.vp):
        raise ConfigError(
            f'reference_initial: sqrt(u_r^2 + v_r^2) = {speed:.6g} m/s must equal the path '
            f'speed v_p(t0) = {k.vp:.6g} m/s (eq. (11)); e.g. v_r = '
            f'{math.copysign(math.sqrt(max(k.vp ** 2 - init.u_r ** 2, 0.0)), init.v_r):.6g}')
    return math.atan2(init.v_r, init.u_r)


def check_feasible(p: ShipParams, path, t0: float, duration: float) -> None:
    """Raise ConfigError if the reference internal dynamics are singular or unstable.

    Checks the parameters and samples the path every 0.1 s (at least 1000 samples). A path
    whose derivatives or kinematics overflow (not finite, or an arithmetic error) is refused
    too, naming the time.
    """
    if p.m11 == p.m22:
        raise ConfigError('model: m11 = m22 makes the reference sway dynamics singular '
                          '(d(gamma)/dt divides by m11 - m22); the planner needs m22 > m11')
    if p.m11 > p.m22:
        raise ConfigError(f'model: m11 = {p.m11:g} > m22 = {p.m22:g} makes the reference sway '
                          f'dynamics unstable for forward motion (linearised rate '
                          f'(d22 + m22 dv_p/dt / v_p) / (m22 - m11) < 0); '
                          f'the planner needs m22 > m11')
    n = max(1000, int(duration / 0.1))
    times = [t0 + duration * i / n for i in range(n + 1)]
    route = getattr(path, 'route', None)
    # A route's stop at its last waypoint comes to rest asymptotically (ship_planner.route):
    # its speed is down to route.min_speed at the latest end of its run.
    floor = MIN_PATH_SPEED if route is None else min(MIN_PATH_SPEED, 0.5 * route.min_speed)
    # Speed first: a path that stops also decelerates without bound just before it stops.
    for t in times:
        d = _finite('derivatives', path.derivatives, t)
        vp = math.hypot(d[1], d[5])
        if not vp >= floor:
            raise ConfigError(f'path: its speed v_p = {vp:.3g} m/s falls below '
                              f'{floor:g} m/s at t = {t:.2f} s; the course beta and '
                              f'the reference sway dynamics are singular there')
    for t in times:
        k = _finite('speed and course (eq. (5)-(8))', lambda t: path_kinematics(path, t), t)
        rate = p.d22 + p.m22 * k.vp_d / k.vp
        if rate <= 0.0:
            fix = '' if route is None else (
                f'; in the stop at the last waypoint make path.stop_rate less than d22 / m22 = '
                f'{round_down(p.d22 / p.m22):g} 1/s')
            raise ConfigError(f'path: it decelerates too hard at t = {t:.2f} s '
                              f'(d22 + m22 dv_p/dt / v_p = {rate:.3g} <= 0): the reference sway '
                              f'dynamics are unstable there{fix}')


def check_duration(path, duration: float) -> None:
    """Raise ConfigError if a route's run lasts longer than its stop at the last waypoint.

    The reference comes to rest at the last waypoint (ship_planner.route); the run may last
    up to the route's ``end``, its arrival plus the settling margin.
    """
    route = getattr(path, 'route', None)
    if route is not None and duration > route.end * (1.0 + 1e-12):
        raise ConfigError(f'duration: {duration:g} s is longer than the route: its reference '
                          f'stops at {route.names.waypoint(len(route.points) - 1)} at t = '
                          f'{route.arrival:.1f} s, and a run may go on '
                          f'{SETTLING_MARGIN:g} s more; make duration at most '
                          f'{math.floor(route.end):g} s, or duration: auto')


def where_on(path, t: float) -> str:
    """Return ' on leg k (waypoint k to k + 1)[, in the turn at waypoint j]' or '' (no route)."""
    route = getattr(path, 'route', None)
    if route is None:
        return ''
    leg, turn = route.leg_at(t), route.turn_at(t)
    if leg >= len(route.leg_lengths):
        return ' (in the stop at the last waypoint)'
    at = f', in the turn at {route.names.waypoint(turn)}' if turn >= 0 else ''
    return f' on {route.names.leg(leg)}{at}'


#: A route's turn must last at least this many control periods: the planner's samples (and its
#: RK4 stages) then follow the turn's curvature instead of stepping over it.
MIN_TURN_PERIODS = 10


def check_turns(path, period: float) -> None:
    """Raise ConfigError if a route's turn is too short for the control period to follow."""
    route = getattr(path, 'route', None)
    if route is None:
        return
    for waypoint, turn in route.turns():
        duration = turn.length / route.speed
        if duration < MIN_TURN_PERIODS * period:
            radius = MIN_TURN_PERIODS * period * route.speed * route.radius / turn.length
            raise ConfigError(f'path: the turn at {route.names.waypoint(waypoint)} lasts '
                              f'{duration:.3g} s, less than {MIN_TURN_PERIODS} control periods '
                              f'({MIN_TURN_PERIODS * period:g} s), so the reference would '
                              f'step over it; make turn_radius at least '
                              f'{round_up(radius):g} m or fly it slower')


def check_limits(planner: 'Planner', steps: int, limits) -> None:
    """Raise ConfigError if the feedforward leaves the actuator limits within steps samples.

    limits: ship_core.limits.ActuatorLimits (tau_u_max, tau_r_max and their rate limits).
    Runs the planner as the run will (same period and substeps), so the check is of the very
    references the controller gets: their feedforward, and its change from one sample to the
    next over the control period. The message names the time, the leg of a route, and how to
    fix it. A reference that fails (PlannerError) is refused the same way.
    """
    # name: [largest value, its time]; the rates as the change over one period.
    worst = {k: [0.0, 0.0] for k in ('tau_u', 'tau_r', 'tau_u_rate', 'tau_r_rate')}
    previous = None
    try:
        for _ in range(steps):  # the samples 0 .. steps - 1 that the planner node publishes
            ref = planner.reference()
            values = {'tau_u': abs(ref.tau_u), 'tau_r': abs(ref.tau_r)}
            if previous is not None:
                values['tau_u_rate'] = abs(ref.tau_u - previous[0]) / planner.period
                values['tau_r_rate'] = abs(ref.tau_r - previous[1]) / planner.period
            for key, value in values.items():
                if value > worst[key][0]:
                    worst[key] = [value, ref.t]
            previous = ref.tau_u, ref.tau_r
            planner.advance()
    except PlannerError as exc:
        where = where_on(planner.path, planner.t)
        raise ConfigError(f'path: {exc}' + (f' (at t = {planner.t:g} s{where})' if where else '')
                          ) from None
    units = {'tau_u': 'N', 'tau_r': 'N m', 'tau_u_rate': 'N/s', 'tau_r_rate': 'N m/s'}
    for key, (value, t) in worst.items():
        limit = getattr(limits, key + '_max')
        if value > limit:
            fix = 'fly it slower (speed)' if key.startswith('tau_u') else \
                'fly it slower (speed) or with wider turns (turn_radius)'
            raise ConfigError(f'path: its feedforward {key.replace("_rate", " rate")} reaches '
                              f'{value:.4g} {units[key]} at t = {t:.2f} s'
                              f'{where_on(planner.path, t)}, beyond limits.{key}_max = '
                              f'{limit:g} {units[key]}; {fix}')


def _finite(what: str, f, t: float) -> tuple:
    """Return f(t), a tuple of numbers; ConfigError naming what and t if one is not finite."""
    try:
        values = f(t)
    except (ArithmeticError, ValueError) as exc:  # e.g. OverflowError of w ** 3
        values, why = None, f'{type(exc).__name__}: {exc}'
    if values is not None and all_finite(values):
        return values
    why = why if values is None else 'not finite'
    raise ConfigError(f'path: its {what} overflow at t = {t:.2f} s ({why}); choose a path of '
                      f'a physically possible size and speed')


class Planner:
    """Regular-formulation planner stepped at the control period (RK4 on gamma)."""

    def __init__(self, params: ShipParams, path, period: float, substeps: int = 1,
                 t0: float = 0.0,
                 init: ReferenceInitial = ReferenceInitial(equilibrium=True)):
        self.p = params
        self.path = path
        self.period = period
        self.substeps = substeps
        self.t0 = t0
        self.k = 0
        self.gamma = initial_gamma(params, path, t0, init)

    @property
    def t(self) -> float:
        """Return the time of the current sample."""
        return self.t0 + self.k * self.period

    def _rate(self, t: float, gamma: float) -> float:
        return gamma_rate(self.p, path_kinematics(self.path, t), gamma)

    def reference(self) -> Reference:
        """Return the reference at the current time; PlannerError if it is not usable."""
        t = self.t
        try:
            ref = reference_at(self.p, path_kinematics(self.path, t), t, self.gamma)
        except (ArithmeticError, ValueError) as exc:  # overflow, math domain error, 1 / 0
            raise PlannerError(f'the reference failed at t = {t:g} s (gamma = {self.gamma:.6g} '
                               f'rad): {type(exc).__name__}: {exc}') from None
        if not plausible_reference(ref):
            raise PlannerError(f'the reference became impossible at t = {t:g} s: '
                               f'{why_implausible(REFERENCE_BOUNDS, ref[1:])}')
        return ref

    def advance(self) -> None:
        """Integrate gamma over one control period; PlannerError if that fails."""
        h = self.period / self.substeps
        g, t = self.gamma, self.t
        f = self._rate
        try:
            for i in range(self.substeps):
                ti = t + i * h
                k1 = f(ti, g)
                k2 = f(ti + 0.5 * h, g + 0.5 * h * k1)
                k3 = f(ti + 0.5 * h, g + 0.5 * h * k2)
                k4 = f(ti + h, g + h * k3)
                g += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        except (ArithmeticError, ValueError) as exc:  # overflow, math domain error, 1 / 0
            raise PlannerError(f'the reference sway dynamics failed from t = {t:g} s (gamma = '
                               f'{self.gamma:.6g} rad): {type(exc).__name__}: {exc}') from None
        if not math.isfinite(g):
            raise PlannerError(f'the reference sway dynamics diverged from t = {t:g} s: gamma = '
                               f'{g} rad (from {self.gamma:.6g} rad)')
        self.gamma = g
        self.k += 1


class SwitchedPlanner:
    """The paper's switched formulation: state u_r, sign s of v_r, ODE (18)/(19) corrected.

    Kept to show that it agrees with :class:`Planner` where it is defined. It switches s when
    v_p^2 - u_r^2 reaches zero, which is where its ODE stops being Lipschitz.
    """

    def __init__(self, params: ShipParams, path, u_r: float, sign: int, t0: float = 0.0):
        self.p, self.path, self.t, self.u_r, self.s = params, path, t0, u_r, sign

    def u_r_rate(self, t: float, u_r: float) -> float:
        """Return u_r' of (18) (s = +1) or corrected (19) (s = -1)."""
        p, k = self.p, path_kinematics(self.path, t)
        vp, w = k.vp, math.sqrt(max(k.vp ** 2 - u_r ** 2, 0.0))
        num = (-vp ** 3 * (p.m22 * vp * k.vp_d + p.d22 * (vp ** 2 - u_r ** 2))
               + p.m11 * u_r * (u_r * k.vp_d * vp ** 2 - self.s * vp * w * k.cross))
        return num / ((p.m11 - p.m22) * u_r * vp ** 3)

    def velocities(self) -> tuple:
        """Return (u_r, v_r, r_r) at the current time, eq. (14) and (17)."""
        k = path_kinematics(self.path, self.t)
        w = math.sqrt(max(k.vp ** 2 - self.u_r ** 2, 0.0))
        if w == 0.0:
            raise PlannerError(f'switched formulation singular at t = {self.t:.3f} s: '
                               f'u_r = v_p, v_r = 0 (r_r of eq. (17) divides by v_r)')
        du = self.u_r_rate(self.t, self.u_r)
        r = k.beta_d - self.s * (self.u_r * k.vp_d - du * k.vp) / (k.vp * w)
        return self.u_r, self.s * w, r

    def advance(self, h: float) -> None:
        """Integrate u_r by h (one RK4 step), switching s at v_r = 0."""
        f, t, u = self.u_r_rate, self.t, self.u_r
        k1 = f(t, u)
        k2 = f(t + 0.5 * h, u + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, u + 0.5 * h * k2)
        k4 = f(t + h, u + h * k3)
        self.u_r = u + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        self.t = t + h
        if self.u_r >= path_kinematics(self.path, self.t).vp:
            self.s = -self.s
