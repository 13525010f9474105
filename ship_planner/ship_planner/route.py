"""A route: waypoints joined by smooth turns, flown at constant speed, as a planner path.

Geometry. Between waypoints the route is straight. At each waypoint between the first and the
last it turns through the deflection D (the angle from one leg's direction to the next's,
positive to the left) along a curve whose curvature rises and falls smoothly over the turn
length L:

    kappa(sigma) = kappa_max sin^2(pi sigma / L),   0 <= sigma <= L,
    L = max(2 |D|, pi / 2) turn_radius,   kappa_max = 2 |D| / L <= 1 / turn_radius

(the integral of kappa is D). ``turn_radius`` is the smallest radius of curvature of the
whole route: turns of 45 deg or more reach it; a smaller course change is spread over the
length of a 45 deg turn, with less curvature. So the slope of the curvature, which the
yaw-moment feedforward follows, is at most 2 / turn_radius^2 in every turn: a turn that
always reached 1 / turn_radius would be 2 |D| turn_radius long, and its slope would grow like
1 / |D| for the small course changes of nearly straight routes. The profile is
symmetric, so the turn leaves the incoming leg and joins the outgoing one at the same
distance d from the waypoint, d = Y / sin(D) with Y the turn's displacement across the
incoming leg (:func:`corner_distance`; d = 1.84 turn_radius for a 90 deg turn, 0.79 for a
small one).

Timing. The route is flown at the constant speed U (arc length s = U t) up to its stop.
With the course theta(s) and the curvature kappa(s) the derivatives are

    x' = U cos(theta),  x'' = -U^2 kappa sin(theta),
    x''' = -U^3 (kappa^2 cos(theta) + kappa_s sin(theta)),

and y likewise (cos -> sin, sin -> -cos). kappa and its slope kappa_s are continuous (sin^2
and its derivative vanish at both ends of a turn), so x, x', x'', x''' and y's are
continuous everywhere. That is what the planner needs: its v_p (= U), beta' (= U kappa) and
beta'' (= U^2 kappa_s) are continuous, so the reference's sway dynamics, r_r and the
feedforward tau_ur, tau_rr (which take the path to its third derivative) are continuous too.
Only the fourth derivative jumps at the ends of a turn; nothing uses it.

Fly-over turns. A waypoint whose ``turn`` is ``fly_over`` is passed straight through: the
route turns only after it, through D + delta to the side of D and then through -delta, two
turns of the same sin^2 profile back to back (curvature and slope vanish where they join),
with delta the root of a 1-D search that puts the end of the second turn on the outgoing
leg (:class:`FlyOver`; delta = 56.0 deg for a 90 deg turn, rejoining the outgoing leg 4.40
turn radii after the waypoint). A fly-by turn passes the waypoint at a distance that grows
with the deflection (0.50 turn radii at 90 deg, 1.2 at 120 deg, 12.7 at 170 deg): it must
be within ``tolerance`` of the waypoint, or the route is refused; a fly-over turn passes
through it, and is the only kind that may turn more than 175 deg (up to 180 deg, a U-turn,
which turns left).

Legs. Leg k runs from waypoint k to waypoint k + 1 (numbered from 1 in every message). Its
part of the route ends at the middle of the fly-by turn at waypoint k + 1, or at the waypoint
itself when it is flown over (the last leg: at the last waypoint), and the next leg begins
there.

The stop. The route ends at its last waypoint: on the straight end of the last leg the speed
decays from U as v = U exp(-c phi(tau)), with c = ``stop_rate`` and phi' = sin^2(pi tau /
(2 T)) rising over T = 1 / c from 0 to 1 (so v, v' and v'' are continuous), timed so that the
reference's distance to the last waypoint is v / c once the ramp is over: it comes to rest
there asymptotically. The planner's sway dynamics stay stable while the speed decays no
faster than d22 / m22 (planner.check_feasible), so a stop in finite time is not possible with
this reference; c must be below d22 / m22 of the model. The route is done (the reference's
last leg complete, :attr:`Route.duration`) when the reference is within ARRIVAL_DISTANCE of
the last waypoint; a run may go on SETTLING_MARGIN s longer (:attr:`Route.end`).

Standard library only: this is the planner's numeric core.
"""

from bisect import bisect_right
from functools import lru_cache
import math
from typing import NamedTuple

from ship_core.config import ConfigError
from ship_core.frames import wrap_angle

#: Waypoints closer than this [m] are the same point.
MIN_LEG = 1e-3
#: Deflections below this [rad] need no turn (the legs are in line).
MIN_DEFLECTION = 1e-9
#: Largest deflection [deg] of a fly-by turn: beyond it the route doubles back on itself
#: (a fly-over turn may turn up to 180 deg).
MAX_DEFLECTION_DEG = 175.0
#: The turn kinds at a waypoint.
FLY_BY, FLY_OVER = 'fly_by', 'fly_over'
TURN_KINDS = (FLY_BY, FLY_OVER)
#: Default waypoint tolerance [m]: the route passes within it of every waypoint, and the
#: ship's track must come within it for the waypoint to count as reached.
DEFAULT_TOLERANCE = 5.0
#: Default decay rate of the speed in the stop at the last waypoint [1/s].
STOP_RATE = 0.2
#: The reference has arrived (the route is done) within this distance of the last waypoint [m].
ARRIVAL_DISTANCE = 0.01
#: How long a run may go on after the reference has arrived [s] (duration: auto).
SETTLING_MARGIN = 10.0
#: Every turn is at least this long, in turn radii: the length of a 45 deg turn.
MIN_TURN_LENGTH = math.pi / 2
#: Farthest a waypoint may be from the odom origin [m] (ship_core.limits.MAX_POSITION).
MAX_WAYPOINT_DISTANCE = 1e7
#: Sub-intervals of a turn whose start positions are stored, and Gauss-Legendre points per
#: sub-interval: positions are exact to rounding (the integrand is analytic).
_SUBINTERVALS = 16
_GAUSS_POINTS = 8


def _gauss_legendre(n: int) -> tuple:
    """Return the nodes and weights of n-point Gauss-Legendre quadrature on [-1, 1]."""
    nodes, weights = [], []
    for i in range(1, n + 1):
        x = math.cos(math.pi * (i - 0.25) / (n + 0.5))
        for _ in range(100):
            p0, p1 = 1.0, x
            for k in range(2, n + 1):
                p0, p1 = p1, ((2 * k - 1) * x * p1 - (k - 1) * p0) / k
            dp = n * (x * p1 - p0) / (x * x - 1.0)
            dx = p1 / dp
            x -= dx
            if abs(dx) < 1e-16:
                break
        nodes.append(x)
        weights.append(2.0 / ((1.0 - x * x) * dp * dp))
    return tuple(nodes), tuple(weights)


_NODES, _WEIGHTS = _gauss_legendre(_GAUSS_POINTS)


def round_down(value: float) -> float:
    """Return value > 0 rounded down to 3 significant digits (a bound that is safe to use)."""
    scale = 10.0 ** (math.floor(math.log10(value)) - 2)
    return math.floor(value / scale * (1 + 1e-12)) * scale


def round_up(value: float) -> float:
    """Return value > 0 rounded up to 3 significant digits."""
    scale = 10.0 ** (math.floor(math.log10(value)) - 2)
    return math.ceil(value / scale * (1 - 1e-12)) * scale


class Turn:
    """The smooth turn through deflection D [rad] with smallest radius R [m], from heading 0."""

    def __init__(self, deflection: float, radius: float):
        self.deflection = deflection
        self.length = max(2.0 * abs(deflection), MIN_TURN_LENGTH) * radius
        h = self.length / _SUBINTERVALS
        self.starts = [(0.0, 0.0)]
        for j in range(_SUBINTERVALS):
            dx, dy = self._integral(j * h, (j + 1) * h)
            x, y = self.starts[-1]
            self.starts.append((x + dx, y + dy))

    def course(self, sigma: float) -> float:
        """Return theta(sigma) - theta(0) [rad]."""
        q = sigma / self.length
        return self.deflection * (q - math.sin(2.0 * math.pi * q) / (2.0 * math.pi))

    def curvature(self, sigma: float) -> tuple:
        """Return kappa [1/m] and its slope kappa_s [1/m^2] at sigma."""
        a = 2.0 * math.pi * sigma / self.length
        k = self.deflection / self.length
        return k * (1.0 - math.cos(a)), k * 2.0 * math.pi / self.length * math.sin(a)

    def _integral(self, a: float, b: float) -> tuple:
        half, mid = 0.5 * (b - a), 0.5 * (b + a)
        sx = sy = 0.0
        for node, weight in zip(_NODES, _WEIGHTS):
            th = self.course(mid + half * node)
            sx += weight * math.cos(th)
            sy += weight * math.sin(th)
        return half * sx, half * sy

    def position(self, sigma: float) -> tuple:
        """Return the position at sigma relative to the turn's start, heading 0 at the start."""
        j = min(int(sigma / self.length * _SUBINTERVALS), _SUBINTERVALS - 1)
        x, y = self.starts[j]
        dx, dy = self._integral(j * self.length / _SUBINTERVALS, sigma)
        return x + dx, y + dy

    @property
    def corner(self) -> float:
        """Return d [m]: the turn starts and ends this far from the waypoint, on the legs."""
        return self.starts[-1][1] / math.sin(self.deflection)


def corner_distance(deflection: float, radius: float) -> float:
    """Return how far from a waypoint [m] a turn through deflection [rad] begins and ends."""
    if abs(deflection) < MIN_DEFLECTION:
        return 0.0
    return Turn(deflection, radius).corner


def _minimise(f, lo: float, hi: float, samples: int = 64) -> tuple:
    """Return (f(x), x) at the smallest f on [lo, hi]: sampled, then a golden-section search."""
    xs = [lo + (hi - lo) * i / samples for i in range(samples + 1)]
    i = min(range(samples + 1), key=lambda i: f(xs[i]))
    a, b = xs[max(i - 1, 0)], xs[min(i + 1, samples)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(80):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return min((f(xs[i]), xs[i]), (fc, c), (fd, d))


@lru_cache(maxsize=4096)
def closest_approach(deflection: float, radius: float) -> float:
    """Return how near [m] the fly-by Turn(deflection, radius) passes its waypoint.

    The waypoint is at (corner, 0) from the turn's start. Computed once per pair (a survey
    repeats the same turns).
    """
    turn = Turn(deflection, radius)
    d = turn.corner

    def distance(sigma):
        x, y = turn.position(sigma)
        return math.hypot(x - d, y)
    return _minimise(distance, 0.0, turn.length)[0]


def _place(x: float, y: float, theta: float, dx: float, dy: float) -> tuple:
    """Return (x, y) + (dx, dy) turned by theta."""
    c, s = math.cos(theta), math.sin(theta)
    return x + c * dx - s * dy, y + s * dx + c * dy


class FlyOver:
    """The fly-over turn through deflection D [rad]: from the waypoint, D + delta, then -delta.

    Both parts are :class:`Turn` s of smallest radius R, back to back; delta (of the sign of
    D; a U-turn, |D| = pi, turns left) puts the end of the second on the outgoing leg's line,
    ``rejoin`` [m] after the waypoint. Raises ValueError when no delta does (not seen for
    any |D| <= pi).
    """

    def __init__(self, deflection: float, radius: float):
        side = 1.0 if deflection >= 0.0 else -1.0
        size = abs(deflection)

        def end(delta):  # the end of both parts, from the waypoint, heading 0 there
            first, second = Turn(size + delta, radius), Turn(-delta, radius)
            x, y = first.position(first.length)
            return _place(x, y, size + delta, *second.position(second.length))

        def miss(delta):  # the end's offset to the left of the outgoing line
            x, y = end(delta)
            return -math.sin(size) * x + math.cos(size) * y
        lo, step = 0.0, math.radians(1.0)
        while miss(lo + step) < 0.0:
            lo += step
            if lo > math.pi:
                raise ValueError(f'no fly-over turn through {math.degrees(size):.1f} deg')
        hi = lo + step
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if miss(mid) < 0.0 else (lo, mid)
        delta = 0.5 * (lo + hi)
        x, y = end(delta)
        self.deflection, self.delta = deflection, side * delta
        self.rejoin = math.cos(size) * x + math.sin(size) * y
        self.parts = (Turn(deflection + self.delta, radius), Turn(-self.delta, radius))


@lru_cache(maxsize=4096)
def fly_over_turn(deflection: float, radius: float) -> FlyOver:
    """Return the FlyOver through deflection [rad] at radius [m], built once per pair."""
    return FlyOver(deflection, radius)


class _Stop:
    """The stop's speed profile: v = U exp(-c phi(tau)), phi' = sin^2(pi tau / 2T), T = 1 / c."""

    def __init__(self, speed: float, rate: float):
        self.speed, self.rate, self.ramp = speed, rate, 1.0 / rate
        self.ramp_distance = self._integral(self.ramp)
        self.ramp_speed = speed * math.exp(-0.5 * rate * self.ramp)
        self.distance = self.ramp_distance + self.ramp_speed / rate  # from its start to rest

    def _phi(self, tau: float) -> tuple:
        """Return phi, phi', phi'' at tau >= 0."""
        if tau >= self.ramp:
            return 0.5 * self.ramp + tau - self.ramp, 1.0, 0.0
        a = math.pi * tau / self.ramp
        return (0.5 * tau - self.ramp / (2 * math.pi) * math.sin(a), math.sin(0.5 * a) ** 2,
                math.pi / (2 * self.ramp) * math.sin(a))

    def _integral(self, tau: float) -> float:
        """Return the distance travelled in [0, tau] within the ramp (Gauss-Legendre)."""
        total, n = 0.0, 4
        for j in range(n):
            a, b = tau * j / n, tau * (j + 1) / n
            half, mid = 0.5 * (b - a), 0.5 * (b + a)
            total += half * sum(w * math.exp(-self.rate * self._phi(mid + half * x)[0])
                                for x, w in zip(_NODES, _WEIGHTS))
        total *= self.speed
        return total

    def state(self, tau: float) -> tuple:
        """Return (distance travelled, v, v', v'') at tau >= 0 into the stop."""
        phi, phi_d, phi_dd = self._phi(tau)
        c = self.rate
        v = self.speed * math.exp(-c * phi)
        if tau >= self.ramp:
            travelled = self.distance - v / c
        else:
            travelled = self._integral(tau)
        return travelled, v, -c * phi_d * v, (c * c * phi_d * phi_d - c * phi_dd) * v

    def time_to(self, remaining: float) -> float:
        """Return tau [s] at which the distance left to rest is remaining (after the ramp)."""
        return self.ramp + math.log(self.ramp_speed / (self.rate * remaining)) / self.rate


class _Piece(NamedTuple):
    s0: float  # arc length at the start [m]
    x0: float
    y0: float
    theta0: float  # course at the start [rad]
    turn: object  # a Turn, or None for a straight piece
    waypoint: int = -1  # 0-based waypoint of a turn


class Progress(NamedTuple):
    """Where the route's reference is: leg (1-based; legs + 1 once finished), distances [m]."""

    leg: int
    legs: int
    legs_completed: int
    leg_to_go: float  # along the route to the end of the active leg
    route_to_go: float  # along the route to the last waypoint
    travelled: float  # along the route from the first waypoint


class Names:
    """How messages name a route's waypoints and legs (k from 0; shown from 1)."""

    def waypoint(self, k: int) -> str:
        """Return the name of waypoint k."""
        return f'waypoint {k + 1}'

    def ends(self, k: int) -> str:
        """Return what leg k joins."""
        return f'waypoint {k + 1} to {k + 2}'

    def leg(self, k: int) -> str:
        """Return the name of leg k, with its ends."""
        return f'leg {k + 1} ({self.ends(k)})'

    def fly_over(self, k: int) -> str:
        """Return how to fly over waypoint k instead."""
        return f'fly over it (fly_over: [{k + 1}], or turn: fly_over for every waypoint)'

    fix_leg = 'or the leg longer'
    fix_turn = 'add a waypoint to make it two turns'


class Route:
    """Waypoints [(x, y)] in the odom frame, flown at speed [m/s] with turns of turn_radius [m].

    turns: the kind of turn (FLY_BY, FLY_OVER) at each waypoint (those of the ends are not
    used); None: every one fly-by. tolerance [m]: how near every fly-by turn must pass its
    waypoint. stop_rate [1/s]: the decay rate of the speed in the stop at the last waypoint.

    Raises ConfigError naming ``where`` and the waypoint or leg (numbered from 1, or as
    ``names`` calls them) when the route cannot be built: fewer than two waypoints, two in
    the same place, one absurdly far away, a fly-by turn that doubles back or passes farther
    than tolerance from its waypoint, a leg too short for the turns at its ends, or a last
    leg too short to stop on.
    """

    def __init__(self, points, speed: float, turn_radius: float, where: str = 'path',
                 names: Names = Names(), tolerance: float = DEFAULT_TOLERANCE, turns=None,
                 stop_rate: float = STOP_RATE):
        pts = [(float(x), float(y)) for x, y in points]
        if len(pts) < 2:
            raise ConfigError(f'{where}: a route needs at least two waypoints, got {len(pts)}')
        self.points, self.speed, self.radius, self.names = tuple(pts), speed, turn_radius, names
        self.tolerance = tolerance
        self.kinds = tuple(turns) if turns is not None else (FLY_BY,) * len(pts)
        for k, (x, y) in enumerate(pts):
            if not math.hypot(x, y) <= MAX_WAYPOINT_DISTANCE:
                raise ConfigError(f'{where}: {names.waypoint(k)} ({x:g}, {y:g}) is '
                                  f'{math.hypot(x, y):.3g} m from the odom origin, beyond the '
                                  f'plausible {MAX_WAYPOINT_DISTANCE:g} m')
        legs = []
        for k in range(len(pts) - 1):
            (xa, ya), (xb, yb) = pts[k], pts[k + 1]
            length = math.hypot(xb - xa, yb - ya)
            if length < MIN_LEG:
                raise ConfigError(f'{where}: {names.waypoint(k)} and {names.waypoint(k + 1)} are '
                                  f'in the same place ({xa:g}, {ya:g}); remove the repeated one')
            legs.append((length, math.atan2(yb - ya, xb - xa)))
        self.leg_lengths = tuple(length for length, _ in legs)
        self.leg_headings = tuple(heading for _, heading in legs)
        turns = [None]  # turns[k]: the Turn (fly-by) or FlyOver at waypoint k, None at the ends
        passing = [0.0]  # how near the route passes each waypoint [m]
        for k in range(1, len(pts) - 1):
            turn, miss = self._turn(k, wrap_angle(legs[k][1] - legs[k - 1][1]), where)
            turns.append(turn)
            passing.append(miss)
        turns.append(None)
        passing.append(0.0)
        self.passing = tuple(passing)
        # How much of the leg before and after each waypoint its turn takes [m].
        before = [t.corner if isinstance(t, Turn) else 0.0 for t in turns]
        after = [t.rejoin if isinstance(t, FlyOver) else b for t, b in zip(turns, before)]
        for k, (length, _) in enumerate(legs):
            need = after[k] + before[k + 1]
            if need > length * (1.0 + 1e-12):
                fix = round_down(turn_radius * length / need)
                over = ' (flown over)' if isinstance(turns[k], FlyOver) else ''
                raise ConfigError(
                    f'{where}: {names.leg(k)} is {length:.3g} m long but its turns need '
                    f'{need:.3g} m at turn_radius {turn_radius:g} m ({after[k]:.3g} m at '
                    f'{names.waypoint(k)}{over}, {before[k + 1]:.3g} m at '
                    f'{names.waypoint(k + 1)}); '
                    f'make turn_radius at most {fix:g} m {names.fix_leg}')
        # The pieces: straight, turn(s), straight, ..., straight, and the run-out beyond the end.
        pieces, ends = [], []
        s, (x, y) = 0.0, pts[0]
        for k, (length, heading) in enumerate(legs):
            straight = max(length - after[k] - before[k + 1], 0.0)
            pieces.append(_Piece(s, x, y, heading, None))
            s += straight
            x, y = x + straight * math.cos(heading), y + straight * math.sin(heading)
            turn = turns[k + 1]
            parts = [(turn, heading)] if isinstance(turn, Turn) else []
            if isinstance(turn, FlyOver):
                ends.append(s)  # leg k ends at the waypoint it flies over
                parts = [(turn.parts[0], heading),
                         (turn.parts[1], heading + turn.parts[0].deflection)]
            elif isinstance(turn, Turn):
                ends.append(s + 0.5 * turn.length)
            elif k + 1 < len(legs):
                ends.append(s)
            for part, theta in parts:
                pieces.append(_Piece(s, x, y, theta, part, k + 1))
                x, y = _place(x, y, theta, *part.position(part.length))
                s += part.length
        self.length = s  # [m] along the route from the first waypoint to the last
        ends.append(s - ARRIVAL_DISTANCE)  # the last leg: once the reference has arrived
        pieces.append(_Piece(s, x, y, legs[-1][1], None))  # the run-out beyond the end
        self.leg_ends = tuple(ends)  # arc length where each leg ends [m]
        self._pieces = pieces
        self._starts = [p.s0 for p in pieces]
        # The stop at the last waypoint, on the straight end of the last leg.
        self.stop_rate = stop_rate
        self._stop = _Stop(speed, stop_rate)
        self.stop_start = s - self._stop.distance  # [m] where the speed begins to decay
        straight_end = pieces[-2].s0
        if self.stop_start < straight_end:
            last = len(pts) - 1
            raise ConfigError(
                f'{where}: {names.leg(last - 1)} is too short to stop on: its straight end has '
                f'{s - straight_end:.3g} m, the stop at {names.waypoint(last)} needs '
                f'{self._stop.distance:.3g} m at {speed:g} m/s with stop_rate {stop_rate:g} '
                f'1/s; fly it slower, make stop_rate larger (below d22 / m22 of the model) or '
                f'the last leg longer')
        self._t_stop = self.stop_start / speed
        #: [s] when the reference is within ARRIVAL_DISTANCE of the last waypoint
        self.arrival = self._t_stop + self._stop.time_to(ARRIVAL_DISTANCE)
        #: [s] the latest time a run of the route may last (the stop's settling margin)
        self.end = self.arrival + SETTLING_MARGIN
        #: [m/s] the reference's speed at end: what the feasibility check must accept
        self.min_speed = self.arc(self.end)[1]

    def _turn(self, k: int, d: float, where: str) -> tuple:
        """Return (the turn at waypoint k through deflection d, how near it passes)."""
        if abs(d) < MIN_DEFLECTION:
            return None, 0.0
        names = self.names
        if self.kinds[k] == FLY_OVER:
            return fly_over_turn(d, self.radius), 0.0
        if abs(d) > math.radians(MAX_DEFLECTION_DEG):
            raise ConfigError(f'{where}: the route turns {math.degrees(abs(d)):.1f} deg at '
                              f'{names.waypoint(k)}; a fly-by turn of more than '
                              f'{MAX_DEFLECTION_DEG:g} deg doubles back: {names.fly_over(k)}, '
                              f'or {names.fix_turn}')
        turn = Turn(d, self.radius)
        miss = closest_approach(d, self.radius)
        if miss > self.tolerance * (1.0 + 1e-12):
            fix = round_down(self.radius * self.tolerance / miss)
            raise ConfigError(f'{where}: the fly-by turn at {names.waypoint(k)} '
                              f'({math.degrees(abs(d)):.1f} deg at turn_radius {self.radius:g} m) '
                              f'passes {miss:.3g} m from it, farther than waypoint_tolerance '
                              f'{self.tolerance:g} m; make turn_radius at most {fix:g} m, or '
                              f'{names.fly_over(k)}')
        return turn, miss

    @property
    def duration(self) -> float:
        """Return the time [s] from the first waypoint to the arrival at the last."""
        return self.arrival

    def arc(self, t: float) -> tuple:
        """Return the arc length [m] at time t, and its first three derivatives."""
        if t <= self._t_stop:
            return self.speed * t, self.speed, 0.0, 0.0
        travelled, v, a, j = self._stop.state(t - self._t_stop)
        return self.stop_start + travelled, v, a, j

    def _piece(self, s: float) -> _Piece:
        return self._pieces[max(0, bisect_right(self._starts, s) - 1)]

    def derivatives(self, t: float) -> tuple:
        """Return (x, x', x'', x''', y, y', y'', y''') at time t (ship_planner.paths.Path)."""
        s, v, a, j = self.arc(t)
        p = self._piece(s)
        sigma = s - p.s0
        c0, s0 = math.cos(p.theta0), math.sin(p.theta0)
        if p.turn is None:
            return (p.x0 + sigma * c0, v * c0, a * c0, j * c0,
                    p.y0 + sigma * s0, v * s0, a * s0, j * s0)
        u = v  # the turns are before the stop: constant speed
        dx, dy = p.turn.position(sigma)
        th = p.theta0 + p.turn.course(sigma)
        k, ks = p.turn.curvature(sigma)
        c, sn = math.cos(th), math.sin(th)
        u2, u3 = u * u, u * u * u
        return (p.x0 + c0 * dx - s0 * dy, u * c, -u2 * k * sn, -u3 * (k * k * c + ks * sn),
                p.y0 + s0 * dx + c0 * dy, u * sn, u2 * k * c, u3 * (ks * c - k * k * sn))

    def turns(self) -> list:
        """Return the route's turns in order, as (0-based waypoint, Turn); two per fly-over."""
        return [(p.waypoint, p.turn) for p in self._pieces if p.turn is not None]

    def turn_at(self, t: float) -> int:
        """Return the 0-based waypoint whose turn the reference is in at time t, or -1."""
        return self._piece(self.arc(t)[0]).waypoint

    def leg_at(self, t: float) -> int:
        """Return the 0-based leg the reference flies at time t (len(legs) once finished)."""
        return min(bisect_right(self.leg_ends, self.arc(t)[0]), len(self.leg_ends))

    def progress(self, t: float) -> Progress:
        """Return where the reference is at time t: its active leg, the distances to go."""
        s = self.arc(t)[0]
        n = len(self.leg_ends)
        done = sum(1 for e in self.leg_ends if e <= s)
        leg_to_go = self.leg_ends[done] - s if done < n else 0.0
        return Progress(min(done, n) + 1, n, done, leg_to_go, max(self.length - s, 0.0),
                        min(s, self.length))
