"""Time-parameterised planar paths with analytic derivatives up to third order.

A path is anything with ``derivatives(t)`` returning
``(x, x', x'', x''', y, y', y'', y''')`` at time t [m, m/s, m/s^2, m/s^3] in the odom frame.
New paths: subclass :class:`Path`, give it a ``kind`` and fields declared with ``param``, and
add it to :data:`PATHS`; scenarios then accept ``path: {kind: <kind>, ...}``.
"""

from dataclasses import dataclass
import math
from typing import ClassVar

from ship_core.config import ConfigError, finite_number, from_dict, param, to_dict, validate
from ship_core.geodesy import datum_error, DEFAULT_DATUM, LocalFrame
from ship_core.limits import MAX_SPEED
from ship_planner.route import (DEFAULT_TOLERANCE, FLY_BY, FLY_OVER, fly_over_turn, round_down,
                                round_up, Route, STOP_RATE, Turn, TURN_KINDS)
from ship_planner.survey import lawnmower, SurveyNames


class Path:
    """Interface of a reference path."""

    kind: ClassVar[str] = ''

    def derivatives(self, t: float) -> tuple:
        """Return (x, x', x'', x''', y, y', y'', y''') at time t."""
        raise NotImplementedError

    def to_dict(self) -> dict:
        """Return the path as a scenario mapping (with its kind)."""
        return {'kind': self.kind, **to_dict(self)}


@dataclass(frozen=True)
class Sinusoid(Path):
    """The paper's eq. (65): x = x0 + speed_x t, y = y0 + amplitude sin(omega t)."""

    kind: ClassVar[str] = 'sinusoid'
    speed_x: float = param(0.03, 'speed along +x', 'm/s', gt=0.0)
    amplitude: float = param(10.0, 'amplitude of the sine along +y', 'm', ge=0.0)
    omega: float = param(0.03, 'angular frequency of the sine', 'rad/s', ge=0.0)
    x0: float = param(0.0, 'x at t = 0', 'm')
    y0: float = param(0.0, 'y at t = 0', 'm')

    def __post_init__(self):
        validate(self)

    def derivatives(self, t):
        a, w = self.amplitude, self.omega
        s, c = math.sin(w * t), math.cos(w * t)
        return (self.x0 + self.speed_x * t, self.speed_x, 0.0, 0.0,
                self.y0 + a * s, a * w * c, -a * w * w * s, -a * w * w * w * c)


@dataclass(frozen=True)
class Line(Path):
    """A straight line at constant speed from (x0, y0) along heading."""

    kind: ClassVar[str] = 'line'
    speed: float = param(0.3, 'speed along the line', 'm/s', gt=0.0)
    heading: float = param(0.0, 'direction of travel, counter-clockwise from +x', 'rad',
                           ge=-2 * math.pi, le=2 * math.pi)
    x0: float = param(0.0, 'x at t = 0', 'm')
    y0: float = param(0.0, 'y at t = 0', 'm')

    def __post_init__(self):
        validate(self)

    def derivatives(self, t):
        vx, vy = self.speed * math.cos(self.heading), self.speed * math.sin(self.heading)
        return self.x0 + vx * t, vx, 0.0, 0.0, self.y0 + vy * t, vy, 0.0, 0.0


@dataclass(frozen=True)
class Circle(Path):
    """A circle of radius about (center_x, center_y) at constant speed."""

    kind: ClassVar[str] = 'circle'
    radius: float = param(20.0, 'radius', 'm', gt=0.0)
    speed: float = param(0.3, 'speed along the circle', 'm/s', gt=0.0)
    clockwise: bool = param(False, 'travel clockwise (seen from +z) instead of counter-clockwise')
    center_x: float = param(0.0, 'x of the centre', 'm')
    center_y: float = param(0.0, 'y of the centre', 'm')
    phase: float = param(0.0, 'polar angle of the start point about the centre', 'rad',
                         ge=-2 * math.pi, le=2 * math.pi)

    def __post_init__(self):
        validate(self)

    def derivatives(self, t):
        rad = self.radius
        w = (-1.0 if self.clockwise else 1.0) * self.speed / rad
        s, c = math.sin(self.phase + w * t), math.cos(self.phase + w * t)
        return (self.center_x + rad * c, -rad * w * s, -rad * w * w * c, rad * w ** 3 * s,
                self.center_y + rad * s, rad * w * c, -rad * w * w * s, -rad * w ** 3 * c)


def _flat(value, where: str):
    """Return a list of pairs [[a0, b0], ...] as the flat list [a0, b0, ...] of the field.

    The field is a ROS double array. Anything else is returned as it is, for the field's own
    check (a list of numbers).
    """
    if not (isinstance(value, (list, tuple)) and value and all(isinstance(v, (list, tuple))
                                                               for v in value)):
        return value
    for i, v in enumerate(value):
        if len(v) != 2:
            raise ConfigError(f'{where}[{i}]: expected a pair [x, y] or [lat, lon], got '
                              f'{list(v)!r}')
        if not all(isinstance(c, (int, float)) and not isinstance(c, bool)
                   and finite_number(c) for c in v):
            raise ConfigError(f'{where}[{i}]: expected two finite numbers, got {list(v)!r}')
    return [c for pair in value for c in pair]


def _numbers(value, where: str):
    """Return a single waypoint number as a list of one (fly_over: 3 is fly_over: [3])."""
    return [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else value


class _RoutePath(Path):
    """A path that is a Route (``self.route``), from points in the odom frame or as [lat, lon]."""

    def _route(self, points, where: str, turns, names=None) -> Route:
        """Build the route of the points with this path's speed, radius, tolerance and stop."""
        extra = {} if names is None else {'names': names}
        return Route(points, self.speed, self.turn_radius, where,
                     tolerance=self.waypoint_tolerance, turns=turns, stop_rate=self.stop_rate,
                     **extra)

    def derivatives(self, t):
        return self.route.derivatives(t)

    def _check_frame(self, field: str) -> list:
        """Return the points of the field in the odom frame [(x, y)] [m]."""
        values = getattr(self, field)
        where = field
        if len(values) % 2:
            raise ConfigError(f'{where}: expected pairs (a flat list needs an even length), '
                              f'got {len(values)} numbers')
        pairs = list(zip(values[0::2], values[1::2]))
        if self.frame == 'local':
            return pairs
        for i, (lat, lon) in enumerate(pairs):
            why = datum_error(lat, lon)
            if why:
                raise ConfigError(f'{where}[{i}]: [{lat:g}, {lon:g}] is not [lat, lon] in '
                                  f'degrees ({why})')
        frame = LocalFrame(self.datum_lat, self.datum_lon)
        local = [frame.to_local(lat, lon) for lat, lon in pairs]
        for i, (lat, lon) in enumerate(pairs):
            far = frame.distance(lat, lon)  # straight, not in the plane: the far side is far
            if far > MAX_DATUM_DISTANCE:
                raise ConfigError(
                    f'{where}[{i}]: [{lat:g}, {lon:g}] is {far / 1e3:.1f} km from the datum '
                    f'({self.datum_lat:g}, {self.datum_lon:g}), more than the '
                    f'{MAX_DATUM_DISTANCE / 1e3:g} km a route may reach from its datum (the odom '
                    f'frame is the tangent plane there); is every point [lat, lon], not '
                    f'[lon, lat], and is the datum that of the route?')
        return local


#: Farthest a geodetic point may be from its datum [m]: the tangent plane's distances are
#: within 0.52 m of the geodesic's there (ship_core.geodesy; 4 mm at 10 km).
MAX_DATUM_DISTANCE = 50e3

_FRAME_DOC = ('coordinates of the points: local (x east, y north in the odom frame [m]) or '
              'geodetic ([lat, lon] in degrees around datum_lat, datum_lon)')
_DATUM_DOC = ('latitude of the origin of the odom frame (the vessel driver datum; the points '
              'are around it when geodetic)')
_SPEED_DOC = 'speed along the route'
_RADIUS_DOC = 'smallest radius of curvature in a turn'
_TOLERANCE_DOC = ('how near the route must pass every waypoint, and the ship come, for the '
                  'waypoint to count as reached')
_TURN_DOC = ('how every waypoint is turned at: fly_by (the turn cuts the corner, within '
             'waypoint_tolerance) or fly_over (through the waypoint, then the turn)')
_STOP_DOC = ('decay rate of the speed in the stop at the last waypoint; below d22 / m22 of '
             'the model')
#: Upper bounds of a route's lengths [m] and speed [m/s] (ship_core.limits).
_MAX_LENGTH = 1e6


@dataclass(frozen=True)
class Waypoints(_RoutePath):
    """A route through waypoints, flown at constant speed with smooth turns (ship_planner.route).

    ``points`` is a list of [x, y] (or [lat, lon]) pairs, or the same as one flat list.
    """

    kind: ClassVar[str] = 'waypoints'
    points: tuple = param((0.0, 0.0, 100.0, 0.0, 100.0, 100.0), 'waypoints: [x0, y0, x1, y1, '
                          '...] or [[x0, y0], [x1, y1], ...]', 'm or deg')
    frame: str = param('local', _FRAME_DOC, choices=('local', 'geodetic'))
    datum_lat: float = param(DEFAULT_DATUM[0], _DATUM_DOC, 'deg', gt=-90.0, lt=90.0)
    datum_lon: float = param(DEFAULT_DATUM[1], 'longitude of the datum', 'deg',
                             ge=-180.0, le=180.0)
    speed: float = param(0.5, _SPEED_DOC, 'm/s', gt=0.0, le=MAX_SPEED)
    turn_radius: float = param(10.0, _RADIUS_DOC, 'm', gt=0.0, le=_MAX_LENGTH)
    waypoint_tolerance: float = param(DEFAULT_TOLERANCE, _TOLERANCE_DOC, 'm', gt=0.0,
                                      le=_MAX_LENGTH)
    turn: str = param(FLY_BY, _TURN_DOC, choices=TURN_KINDS)
    fly_over: tuple = param((), 'waypoints flown over whatever turn says, numbered from 1')
    fly_by: tuple = param((), 'waypoints flown by whatever turn says, numbered from 1')
    stop_rate: float = param(STOP_RATE, _STOP_DOC, '1/s', gt=0.0, le=100.0)

    def __post_init__(self):
        validate(self)
        points = self._check_frame('points')
        route = self._route(points, 'points', self._turn_kinds(len(points)))
        object.__setattr__(self, 'route', route)

    def _turn_kinds(self, n: int) -> list:
        """Return the turn kind of each of n waypoints (turn, fly_over, fly_by)."""
        kinds = [self.turn] * n
        seen = {}
        for field, kind in (('fly_over', FLY_OVER), ('fly_by', FLY_BY)):
            for i, number in enumerate(getattr(self, field)):
                if number != int(number) or not 2 <= number <= n - 1:
                    raise ConfigError(f'{field}[{i}]: {number:g} is not a waypoint with a turn; '
                                      f'give waypoint numbers from 2 to {n - 1} (numbered from 1, '
                                      f'the first and the last have no turn)')
                k = int(number) - 1
                if seen.get(k, kind) != kind:
                    raise ConfigError(f'{field}[{i}]: waypoint {k + 1} is in both fly_over and '
                                      f'fly_by; keep it in one')
                seen[k] = kind
                kinds[k] = kind
        return kinds

    _parse_points = staticmethod(_flat)
    _parse_fly_over = _parse_fly_by = staticmethod(_numbers)


@dataclass(frozen=True)
class Survey(_RoutePath):
    """A lawnmower pattern over a convex polygon (ship_planner.survey), flown as a route."""

    kind: ClassVar[str] = 'survey'
    area: tuple = param((0.0, 0.0, 200.0, 0.0, 200.0, 100.0, 0.0, 100.0), 'vertices of the '
                        'convex area, in order: [x0, y0, ...] or [[x0, y0], ...]', 'm or deg')
    frame: str = param('local', _FRAME_DOC, choices=('local', 'geodetic'))
    datum_lat: float = param(DEFAULT_DATUM[0], _DATUM_DOC, 'deg', gt=-90.0, lt=90.0)
    datum_lon: float = param(DEFAULT_DATUM[1], 'longitude of the datum', 'deg',
                             ge=-180.0, le=180.0)
    spacing: float = param(40.0, 'distance between neighbouring lines', 'm', gt=0.0,
                           le=_MAX_LENGTH)
    line_heading: float = param(0.0, 'direction of the lines, counter-clockwise from +x (east)',
                                'rad', ge=-2 * math.pi, le=2 * math.pi)
    first_direction: str = param('along', 'the first line runs along line_heading or against '
                                 'it', choices=('along', 'against'))
    start_side: str = param('right', 'side of the area (seen along line_heading) of the first '
                            'line', choices=('right', 'left'))
    extend_lines: bool = param(True, 'extend each line beyond the area by the corner distance '
                               'of a 90 deg fly-by turn (1.84 turn_radius), so that it is '
                               'straight across the whole area')
    speed: float = param(0.5, _SPEED_DOC, 'm/s', gt=0.0, le=MAX_SPEED)
    turn_radius: float = param(10.0, _RADIUS_DOC, 'm', gt=0.0, le=_MAX_LENGTH)
    waypoint_tolerance: float = param(DEFAULT_TOLERANCE, _TOLERANCE_DOC + ' (the ends of the '
                                      'lines)', 'm', gt=0.0, le=_MAX_LENGTH)
    turn: str = param(FLY_BY, _TURN_DOC, choices=TURN_KINDS)
    stop_rate: float = param(STOP_RATE, _STOP_DOC, '1/s', gt=0.0, le=100.0)

    def __post_init__(self):
        validate(self)
        polygon = self._check_frame('area')
        # Each 90 deg turn: how much of the line before it and of the link after it it takes.
        if self.turn == FLY_OVER:
            before, after = 0.0, fly_over_turn(math.pi / 2, self.turn_radius).rejoin
        else:
            before = after = Turn(math.pi / 2, self.turn_radius).corner
        points = lawnmower(polygon, self.spacing, self.line_heading, self.first_direction,
                           self.start_side, before if self.extend_lines else 0.0)
        need = before + after
        if len(points) > 2 and self.spacing < need * (1 - 1e-12):  # more than one line
            fix = round_down(self.turn_radius * self.spacing / need)
            raise ConfigError(f'spacing: {self.spacing:g} m is less than the two 90 deg '
                              f'{self.turn.replace("_", "-")} turns between lines need '
                              f'({need:.3g} m at turn_radius {self.turn_radius:g} m); make '
                              f'spacing at least {round_up(need):g} m or turn_radius at most '
                              f'{fix:g} m')
        route = self._route(points, 'area', [self.turn] * len(points), SurveyNames())
        object.__setattr__(self, 'route', route)
        object.__setattr__(self, 'polygon', tuple(polygon))  # the area in the odom frame

    _parse_area = staticmethod(_flat)


PATHS = {cls.kind: cls for cls in (Sinusoid, Line, Circle, Waypoints, Survey)}
#: The kinds that are routes: their paths have a ``route`` (ship_planner.route.Route).
ROUTE_KINDS = (Waypoints.kind, Survey.kind)


#: Keys that a path kind needs (no default would mean anything), with an example of each.
REQUIRED = {
    'waypoints': {'points': 'points: [[0, 0], [100, 0], [100, 50]]'},
    'survey': {'area': 'area: [[0, 0], [200, 0], [200, 100], [0, 100]]',
               'spacing': 'spacing: 40.0'},
}


def path_from_dict(data, where: str = 'path') -> Path:
    """Build a path from a scenario mapping ``{kind: ..., <fields>}``."""
    if not isinstance(data, dict) or 'kind' not in data:
        raise ConfigError(f'{where}: expected a mapping with a "kind" key, one of '
                          f'{", ".join(PATHS)}; got {data!r}')
    rest = dict(data)
    kind = rest.pop('kind')
    if not isinstance(kind, str) or kind not in PATHS:
        raise ConfigError(f'{where}.kind: must be one of {", ".join(PATHS)}, got {kind!r}')
    for key, example in REQUIRED.get(kind, {}).items():
        if key not in rest:
            raise ConfigError(f'{where}.{key}: a {kind} path needs it; give it, e.g. {example}')
    return from_dict(PATHS[kind], rest, where + '.')
