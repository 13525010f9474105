"""Lawnmower survey patterns: parallel lines over a convex polygon, as route waypoints.

The lines run along ``line_heading`` (rad, counter-clockwise from +x, the odom frame's east)
``spacing`` apart, centred across the area: n = ceil(width / spacing) lines (at least one),
where width is the area's extent across the lines, so that swaths one spacing wide cover the
whole width.

Each line spans its swath: the part of the area within half a spacing of it, so that the
straight lines cover the whole area. Where two lines are joined, both end at the farther of
their two ends, so that the link between them is perpendicular to the lines and the turns are
of exactly 90 deg; then every end is extended by ``extension`` (the corner distance of a 90 deg
turn, so that the turns, which begin before a line's end, lie outside the area).

The first line is the one at the area's ``start_side`` ('left' or 'right' of line_heading)
and runs along line_heading (``first_direction`` 'along') or against it ('against'); the
lines alternate from there. Standard library only.
"""

import math

from ship_core.config import ConfigError
from ship_planner.route import Names


def convexity_error(polygon) -> str:
    """Return why polygon [(x, y)] is not a simple convex polygon, or '' when it is."""
    n = len(polygon)
    if n < 3:
        return f'a polygon needs at least three vertices, got {n}'
    sign = 0.0
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = polygon[i - 1], polygon[i], polygon[(i + 1) % n]
        if math.hypot(bx - ax, by - ay) < 1e-3:
            return f'vertices {(i - 1) % n + 1} and {i + 1} are in the same place'
        cross = (bx - ax) * (cy - by) - (by - ay) * (cx - bx)
        if abs(cross) < 1e-9:
            continue
        if sign and cross * sign < 0:
            return (f'it is not convex at vertex {i + 1}; survey each convex part as an area of '
                    f'its own')
        sign = sign or cross
    if not sign:
        return 'its vertices are on one line (no area)'
    turning = 0.0
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i - 1], polygon[i]
        (cx, cy) = polygon[(i + 1) % n]
        turning += math.remainder(math.atan2(cy - by, cx - bx) - math.atan2(by - ay, bx - ax),
                                  2 * math.pi)
    if abs(abs(turning) - 2 * math.pi) > 1e-6:
        return 'its edges cross (it winds more than once); list the vertices in order'
    return ''


#: Most lines of a survey: a spacing that gives more is refused before they are made.
MAX_LINES = 10000


def _along_across(polygon, line_heading: float) -> list:
    """Return the polygon as (a, w): a along the lines, w across them (left of line_heading)."""
    c, s = math.cos(line_heading), math.sin(line_heading)
    return [(x * c + y * s, -x * s + y * c) for x, y in polygon]


def line_count(polygon, spacing: float, line_heading: float, where: str = 'area') -> int:
    """Return how many lines cover the convex polygon; ConfigError for a bad area or spacing."""
    why = convexity_error(polygon)
    if why:
        raise ConfigError(f'{where}: {why}')
    ws = [w for _, w in _along_across(polygon, line_heading)]
    width = max(ws) - min(ws)
    # A width that exceeds n spacings by less than 0.1 % of one (rounded corners) gets n lines.
    n = max(1, int(math.ceil(min(width / spacing, 1e12) - 1e-3)))
    if n > MAX_LINES:
        raise ConfigError(f'spacing: {spacing:g} m gives {n} lines across the {width:.4g} m '
                          f'wide area, more than {MAX_LINES}; make the spacing wider')
    return n


def _chord(local, w: float) -> list:
    """Return the a of the polygon's boundary at the offset w (empty outside it)."""
    hits = []
    for i in range(len(local)):
        (a0, w0), (a1, w1) = local[i - 1], local[i]
        if (w0 - w) * (w1 - w) <= 0.0 and w0 != w1:
            hits.append(a0 + (a1 - a0) * (w - w0) / (w1 - w0))
        elif w0 == w1 == w:
            hits += [a0, a1]
    return hits


def _swath(local, lo: float, hi: float) -> list:
    """Return [a_min, a_max] of the convex polygon between the offsets lo and hi."""
    a = _chord(local, lo) + _chord(local, hi) + [a for a, w in local if lo <= w <= hi]
    return [min(a), max(a)]


def lawnmower(polygon, spacing: float, line_heading: float, first_direction: str = 'along',
              start_side: str = 'right', extension: float = 0.0, where: str = 'area') -> list:
    """Return the waypoints [(x, y)] of a lawnmower pattern over a convex polygon [(x, y)].

    Each line spans its swath, the band of one spacing centred on it (within the area), so
    that the straight part of the lines covers the whole area; joined lines end together
    (see the module docstring).
    """
    n = line_count(polygon, spacing, line_heading, where)
    c, s = math.cos(line_heading), math.sin(line_heading)
    local = _along_across(polygon, line_heading)
    w_lo, w_hi = min(w for _, w in local), max(w for _, w in local)
    first = 0.5 * (w_lo + w_hi) - 0.5 * (n - 1) * spacing
    offsets = [first + j * spacing for j in range(n)]
    if start_side == 'left':
        offsets.reverse()
    spans = [_swath(local, max(w - 0.5 * spacing, w_lo), min(w + 0.5 * spacing, w_hi))
             for w in offsets]
    forward = [(j % 2 == 0) == (first_direction == 'along') for j in range(n)]
    for j in range(n - 1):  # line j's last end joins line j + 1's first end
        if forward[j]:  # both at the high end of a
            spans[j][1] = spans[j + 1][1] = max(spans[j][1], spans[j + 1][1])
        else:
            spans[j][0] = spans[j + 1][0] = min(spans[j][0], spans[j + 1][0])
    points = []
    for w, (lo, hi), fwd in zip(offsets, spans, forward):
        lo, hi = lo - extension, hi + extension
        for a in ((lo, hi) if fwd else (hi, lo)):
            points.append((a * c - w * s, a * s + w * c))
    return points


class SurveyNames(Names):
    """How messages name a survey's waypoints and legs: its lines and the links between them."""

    def waypoint(self, k: int) -> str:
        """Return the name of waypoint k (from 0): a line's start or end."""
        return f'the {"start" if k % 2 == 0 else "end"} of line {k // 2 + 1}'

    def ends(self, k: int) -> str:
        """Return what leg k (from 0) is: a line, or the link between two lines."""
        if k % 2 == 0:
            return f'line {k // 2 + 1}'
        return f'the link from line {k // 2 + 1} to line {k // 2 + 2}'

    leg = ends

    def fly_over(self, k: int) -> str:
        """Return how to fly over the line ends instead."""
        return 'fly over the ends of the lines (turn: fly_over)'

    fix_leg = 'or set extend_lines: true'
    fix_turn = 'change first_direction or start_side'
