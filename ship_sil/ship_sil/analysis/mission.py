"""A route's outcome from a recorded run (path kinds waypoints and survey): what the ship did.

The route is rebuilt from the scenario stored in the bag (the planner's own code,
ship_planner.route), so the legs and waypoints are the planner's.

Reached, by the ship. A waypoint is reached when the ship's own recorded position (the
plant's ground truth when the bag has it, else the odometry) came within the route's
``waypoint_tolerance`` of it at any time; its closest approach and the time of it are kept
either way, and the time it was reached, in the waypoints' order where the track allows
(:func:`waypoint_passes`). Leg k (waypoint k to k + 1) is completed when
its waypoint k + 1 was reached. What the reference did is kept beside it
(``completed_by_reference``: the reference reached the leg's end within the run, what the
planner reports on planner/status).

Errors per leg. A sample belongs to the leg that the reference flies at its time
(Route.leg_at: leg k ends in the middle of the fly-by turn at waypoint k + 1, or at the
waypoint when it is flown over). Its error, ship minus reference position, is split along the
reference's direction of travel (the path's tangent at that time):

* along-track error: positive when the ship is ahead of its reference;
* cross-track error: positive when the ship is to the left of the path.

Samples after the reference's arrival at the last waypoint belong to no leg.

Coverage, on a survey. The fraction of the survey area within half the line spacing of the
ship's track (its recorded positions), on a grid of cells spacing / 40 wide
(:func:`survey_coverage`); the cells outside are the gaps, drawn on the XY figure.
"""

import math

import numpy as np
from scipy.spatial import cKDTree
from ship_core.config import ConfigError
from ship_planner.paths import path_from_dict, ROUTE_KINDS

#: Cells per line spacing of the coverage grid.
COVERAGE_CELLS = 40


def route_path_of(scenario: dict):
    """Return the path of a scenario mapping (as stored in a bag) if it is a route, else None."""
    path = (scenario or {}).get('path') or {}
    if path.get('kind') not in ROUTE_KINDS:
        return None
    try:
        return path_from_dict(path)
    except ConfigError:
        return None  # a bag whose stored route no longer builds: no per-leg analysis


def route_of(scenario: dict):
    """Return the Route of a scenario mapping (as stored in a bag), or None for other paths."""
    path = route_path_of(scenario)
    return None if path is None else path.route


def track_errors(run, route) -> tuple:
    """Return (legs, along, cross): the 0-based leg and the errors [m] of every sample."""
    state = run.true_state
    legs = np.array([route.leg_at(t) for t in run.t], dtype=int)
    along = np.empty(len(run.t))
    cross = np.empty(len(run.t))
    for i, t in enumerate(run.t):
        d = route.derivatives(t)
        course = math.atan2(d[5], d[1])
        ex, ey = state[i, 0] - run.ref[i, 0], state[i, 1] - run.ref[i, 1]
        c, s = math.cos(course), math.sin(course)
        along[i] = ex * c + ey * s
        cross[i] = -ex * s + ey * c
    return legs, along, cross


def waypoint_passes(t, xy, points, tolerance: float) -> list:
    """Return, per waypoint, how near the track xy [(x, y)] at times t [s] came, and when.

    Each entry: waypoint (from 1), closest_m and closest_t_s (over the whole track), reached
    (the track came within tolerance of it, at any time), reached_t_s (when; None when not
    reached). The time is that of the waypoints in their order where the track has one: the
    first time within tolerance after the previous reached waypoint's, so that the outgoing
    leg of a U-turn, which passes a later waypoint on the way out, reaches it on the way back;
    else the first time within tolerance.
    """
    t, xy = np.asarray(t, dtype=float), np.asarray(xy, dtype=float).reshape(-1, 2)
    out, after = [], -math.inf
    for k, (wx, wy) in enumerate(points):
        row = {'waypoint': k + 1, 'closest_m': None, 'closest_t_s': None, 'reached': False,
               'reached_t_s': None}
        d = np.hypot(xy[:, 0] - wx, xy[:, 1] - wy)
        if len(d) and np.isfinite(d).any():
            i = int(np.nanargmin(d))
            within = t[d <= tolerance]
            row.update(closest_m=float(d[i]), closest_t_s=float(t[i]), reached=bool(within.size))
            if within.size:
                later = within[within >= after]
                row['reached_t_s'] = float(later[0] if later.size else within[0])
                after = max(after, row['reached_t_s'])
        out.append(row)
    return out


def _inside_convex(polygon, x, y) -> np.ndarray:
    """Return where the points (x, y) are inside the convex polygon [(x, y)] (either winding)."""
    sides = []
    for (ax, ay), (bx, by) in zip(polygon, polygon[1:] + polygon[:1]):
        sides.append((bx - ax) * (y - ay) - (by - ay) * (x - ax))
    sides = np.array(sides)
    return (sides >= 0).all(axis=0) | (sides <= 0).all(axis=0)


def survey_coverage(polygon, spacing: float, xy) -> tuple:
    """Return (fraction covered, gap cells [(x, y)], cell size [m]) of a survey's area.

    A cell (its centre) of the area is covered when a point of the track xy is within half
    the line spacing of it. The grid has COVERAGE_CELLS cells per spacing, centred in the
    area's bounding box.
    """
    polygon = [tuple(map(float, p)) for p in polygon]
    cell = spacing / COVERAGE_CELLS
    xs, ys = zip(*polygon)
    gx = np.arange(min(xs) + 0.5 * cell, max(xs), cell)
    gy = np.arange(min(ys) + 0.5 * cell, max(ys), cell)
    mx, my = np.meshgrid(gx, gy)
    inside = _inside_convex(polygon, mx.ravel(), my.ravel())
    cells = np.column_stack([mx.ravel()[inside], my.ravel()[inside]])
    track = np.asarray(xy, dtype=float).reshape(-1, 2)
    track = track[np.isfinite(track).all(axis=1)]
    if not len(cells):
        return 0.0, cells, cell
    if not len(track):
        return 0.0, cells, cell
    dist, _ = cKDTree(track).query(cells, distance_upper_bound=0.5 * spacing)
    covered = np.isfinite(dist)
    return float(covered.mean()), cells[~covered], cell


def mission_metrics(run, route, errors: tuple = None, path=None) -> dict:
    """Return the route's waypoints, legs and errors: the 'mission' entry of metrics.json.

    errors: track_errors(run, route) when already computed; path: the route's path record
    (a survey's gives the coverage).
    """
    legs, along, cross = errors if errors is not None else track_errors(run, route)
    end = route.arc(float(run.t[-1]))[0] if len(run.t) else 0.0
    xy = run.true_state[:, :2]
    passes = waypoint_passes(run.t, xy, route.points, route.tolerance)
    out = []
    for k, length in enumerate(route.leg_lengths):
        mine = legs == k
        row = {'leg': k + 1, 'from_waypoint': k + 1, 'to_waypoint': k + 2,
               'length_m': length, 'completed': passes[k + 1]['reached'],
               'completed_by_reference': route.leg_ends[k] <= end + 1e-9,
               'samples': int(mine.sum())}
        if mine.any():
            row.update({
                'cross_track_rms_m': float(np.sqrt(np.mean(cross[mine] ** 2))),
                'cross_track_max_m': float(np.abs(cross[mine]).max()),
                'along_track_rms_m': float(np.sqrt(np.mean(along[mine] ** 2))),
                'along_track_max_m': float(np.abs(along[mine]).max()),
            })
        out.append(row)
    mission = {
        'waypoints': [list(p) for p in route.points],
        'waypoint_tolerance_m': route.tolerance,
        'turns': list(route.kinds[1:-1]),
        'route_length_m': route.length,
        'route_duration_s': route.duration,
        'waypoints_total': len(route.points),
        'waypoints_reached': sum(1 for p in passes if p['reached']),
        'waypoint_passes': passes,
        'last_waypoint_reached_t_s': passes[-1]['reached_t_s'],
        'legs_total': len(route.leg_lengths),
        'legs_completed': sum(1 for row in out if row['completed']),
        'legs_completed_by_reference': sum(1 for row in out if row['completed_by_reference']),
        'legs': out,
    }
    if path is not None and hasattr(path, 'polygon'):
        fraction, gaps, cell = survey_coverage(path.polygon, path.spacing, xy)
        mission['coverage'] = {'fraction': fraction, 'swath_half_width_m': 0.5 * path.spacing,
                               'cell_m': cell, 'gap_cells': int(len(gaps))}
    return mission


def legs_line(mission: dict) -> str:
    """Return the run summary's line on a route: what the ship reached, cross-track errors."""
    done, total = mission['legs_completed'], mission['legs_total']
    names = ', '.join(str(row['leg']) for row in mission['legs'] if row['completed'])
    worst = ', '.join(f'{row["leg"]}: {row["cross_track_max_m"]:.3g}'
                      if 'cross_track_max_m' in row else f'{row["leg"]}: -'
                      for row in mission['legs'])
    passes = mission['waypoint_passes']
    reached = (f'{mission["waypoints_reached"]} of {mission["waypoints_total"]} waypoints '
               f'reached by the ship (within {mission["waypoint_tolerance_m"]:g} m)')
    missed = [p for p in passes if not p['reached'] and p['closest_m'] is not None]
    if missed:
        reached += '; missed: ' + ', '.join(
            f'waypoint {p["waypoint"]} (closest {p["closest_m"]:.3g} m at t = '
            f'{p["closest_t_s"]:.1f} s)' for p in missed)
    last = mission['last_waypoint_reached_t_s']
    reached += (f'; the last waypoint reached at t = {last:.1f} s' if last is not None else
                '; the last waypoint not reached')
    if 'coverage' in mission:
        c = mission['coverage']
        reached += (f'; survey coverage {100 * c["fraction"]:.1f} % (of the area within '
                    f'{c["swath_half_width_m"]:g} m of the track)')
    return (f'route: {done} of {total} legs completed ({"legs " + names if names else "none"}) '
            f'by the ship: {reached}; largest cross-track error per leg [m] (leg: error, - no '
            f'samples): {worst}')
