"""Time-parameterised planar paths with analytic derivatives up to third order.

A path is anything with ``derivatives(t)`` returning
``(x, x', x'', x''', y, y', y'', y''')`` at time t [m, m/s, m/s^2, m/s^3] in the odom frame.
New paths: subclass :class:`Path`, give it a ``kind`` and fields declared with ``param``, and
add it to :data:`PATHS`; scenarios then accept ``path: {kind: <kind>, ...}``.
"""

from dataclasses import dataclass
import math
from typing import ClassVar

from ship_core.config import ConfigError, from_dict, param, to_dict, validate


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


PATHS = {cls.kind: cls for cls in (Sinusoid, Line, Circle)}


def path_from_dict(data, where: str = 'path') -> Path:
    """Build a path from a scenario mapping ``{kind: ..., <fields>}``."""
    if not isinstance(data, dict) or 'kind' not in data:
        raise ConfigError(f'{where}: expected a mapping with a "kind" key, one of '
                          f'{", ".join(PATHS)}; got {data!r}')
    rest = dict(data)
    kind = rest.pop('kind')
    if not isinstance(kind, str) or kind not in PATHS:
        raise ConfigError(f'{where}.kind: must be one of {", ".join(PATHS)}, got {kind!r}')
    return from_dict(PATHS[kind], rest, where + '.')
