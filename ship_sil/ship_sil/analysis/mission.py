"""Errors per leg of a route (path kinds waypoints and survey), from a recorded run.

The route is rebuilt from the scenario stored in the bag (the planner's own code,
ship_planner.route), so the legs are the planner's. A sample belongs to the leg that the
reference flies at its time (Route.leg_at: leg k ends in the middle of the turn at waypoint
k + 1). Its error, ship minus reference position, is split along the reference's direction of
travel (the path's tangent at that time):

* along-track error: positive when the ship is ahead of its reference;
* cross-track error: positive when the ship is to the left of the path.

A leg is completed when the reference has reached its end within the run (what the planner
reports on planner/status); samples after the last waypoint belong to no leg.
"""

import math

import numpy as np
from ship_core.config import ConfigError
from ship_planner.paths import path_from_dict, ROUTE_KINDS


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


def mission_metrics(run, route, errors: tuple = None) -> dict:
    """Return the route's legs with their errors: the 'mission' entry of metrics.json.

    errors: track_errors(run, route) when already computed.
    """
    legs, along, cross = errors if errors is not None else track_errors(run, route)
    end = route.speed * float(run.t[-1]) if len(run.t) else 0.0
    out = []
    for k, length in enumerate(route.leg_lengths):
        mine = legs == k
        row = {'leg': k + 1, 'from_waypoint': k + 1, 'to_waypoint': k + 2,
               'length_m': length, 'completed': route.leg_ends[k] <= end + 1e-9,
               'samples': int(mine.sum())}
        if mine.any():
            row.update({
                'cross_track_rms_m': float(np.sqrt(np.mean(cross[mine] ** 2))),
                'cross_track_max_m': float(np.abs(cross[mine]).max()),
                'along_track_rms_m': float(np.sqrt(np.mean(along[mine] ** 2))),
                'along_track_max_m': float(np.abs(along[mine]).max()),
            })
        out.append(row)
    return {
        'waypoints': [list(p) for p in route.points],
        'route_length_m': route.length,
        'route_duration_s': route.duration,
        'legs_total': len(route.leg_lengths),
        'legs_completed': sum(1 for row in out if row['completed']),
        'legs': out,
    }


def legs_line(mission: dict) -> str:
    """Return the run summary's line on a route: legs completed and cross-track errors."""
    done, total = mission['legs_completed'], mission['legs_total']
    names = ', '.join(str(row['leg']) for row in mission['legs'] if row['completed'])
    worst = ', '.join(f'{row["leg"]}: {row["cross_track_max_m"]:.3g}'
                      if 'cross_track_max_m' in row else f'{row["leg"]}: -'
                      for row in mission['legs'])
    return (f'route: {done} of {total} legs completed ({"legs " + names if names else "none"}); '
            f'largest cross-track error per leg [m] (leg: error, - not reached): {worst}')
