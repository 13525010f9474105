"""The library's vessels on a line, a circle and the harbour route, through the offline loop.

Every vessel of ``vessels/`` sails three paths at its ``typical_speed`` U with the robust law,
its own thrusters and limits (the scenario's ``vessel:``), in calm water and in a 0.1 m/s
current towards +y:

* ``line``: along +x, started 0.5 m to its side at U, 200 s;
* ``circle``: radius U / 0.1 rad/s (a course rate of 0.1 rad/s), or ``TURN_LENGTHS``
  vessel lengths where that is larger, started on it, 300 s;
* ``route``: ``scenarios/harbour_route.yaml`` in its local frame, its waypoints, turn
  radius and waypoint tolerance scaled by U / (the route's 1 m/s), so that it cruises for
  the same time and turns at the same course rate, or by more where the turn radius would
  be below ``TURN_LENGTHS`` lengths; started on the first waypoint at U, to its stop at the
  last waypoint (``duration: auto``) with a stop rate of at most half the vessel's
  d22 / m22 (the planner's bound, ship_planner.route).

``TURN_LENGTHS`` = 5: twice the radius of a hard-over turn that IMO's manoeuvring standard
(MSC.137(76): tactical diameter at most 5 lengths) allows, so that a tracked turn leaves the
law a margin on any ship.

A circle whose steady turn at U needs more than the vessel's limits (the hull's steady state
solved: :func:`steady_turn_need`) is reported infeasible with what it needs, not sailed.

Measured per run after ``AFTER`` s: the largest and the median distance to the
time-parametrised reference, and to the path's geometry; the share of saturated steps. A
scenario the SIL refuses (e.g. a route whose feedforward exceeds the vessel's limits) or a
run that diverges is reported with its one-line reason.
"""

import math

import numpy as np
from scipy.optimize import fsolve
from ship_core.config import ConfigError
from ship_core.manoeuvring import hull_accelerations
from ship_planner.route import STOP_RATE
from ship_sil.analysis.targets import path_distance, ROUTE_FILE, run_offline
from ship_sil.scenario import load_scenario
from ship_sil.vessels import library, load_vessel

PATHS = ('line', 'circle', 'route')
CURRENTS = (0.0, 0.1)  # [m/s], towards +y
AFTER = 100.0  # [s]
LINE_OFFSET = 0.5  # [m]
COURSE_RATE = 0.1  # [rad/s] of the circle
TURN_LENGTHS = 5.0  # smallest turning radius of the targets, in vessel lengths
DURATION = {'line': 200.0, 'circle': 300.0}


def route_path(speed: float, length: float = 0.0, stop_rate: float = STOP_RATE) -> tuple:
    """Return (path mapping, duration 'auto') of the harbour route scaled to a vessel.

    Scaled by speed / the route's speed, or by more where its turn radius would be below
    TURN_LENGTHS x length [m]; its stop rate at most stop_rate [1/s].
    """
    path = load_scenario(str(ROUTE_FILE)).path
    k = max(speed / path.speed, TURN_LENGTHS * length / path.turn_radius)
    points = [[k * x, k * y] for x, y in path.route.points]
    return ({'kind': 'waypoints', 'frame': 'local', 'points': points, 'speed': speed,
             'turn_radius': k * path.turn_radius,
             'waypoint_tolerance': k * path.waypoint_tolerance,
             'stop_rate': min(path.stop_rate, stop_rate)}, 'auto')


def scenario(vessel: str, path: str, current: float, speed: float = None) -> dict:
    """Return the scenario mapping of one vessel target run (speed: default the typical)."""
    v = load_vessel(vessel)
    u = v.typical_speed if speed is None else float(speed)
    start = {'x': 0.0, 'y': 0.0, 'psi': 0.0, 'u': u, 'v': 0.0, 'r': 0.0}
    if path == 'line':
        p, duration = {'kind': 'line', 'speed': u, 'heading': 0.0}, DURATION['line']
        start['y'] = -LINE_OFFSET
    elif path == 'circle':
        radius = max(u / COURSE_RATE, TURN_LENGTHS * v.length)
        p = {'kind': 'circle', 'radius': radius, 'speed': u, 'center_x': 0.0,
             'center_y': 0.0, 'phase': 0.0}
        duration = DURATION['circle']
        start.update(x=radius, psi=math.pi / 2)
    elif path == 'route':
        model = v.nominal_model()
        p, duration = route_path(u, v.length, 0.5 * model.d22 / model.m22)
        start = None  # a route starts on its first waypoint along its first leg
    else:
        raise ValueError(f'unknown path {path!r}; use one of {", ".join(PATHS)}')
    data = {'name': f'{vessel}_{path}_{int(round(current * 100))}', 'vessel': vessel,
            'duration': duration, 'path': p, 'reference_initial': {'equilibrium': True},
            'controller': {'law': 'robust'},
            'disturbance': {'current': {'speed': current, 'direction': math.pi / 2}}}
    if start is not None:
        data['initial_state'] = start
    return data


def steady_turn_need(hull, speed: float, radius: float) -> tuple:
    """Return (surge force [N], yaw moment [N m]) that hold a steady turn of the hull.

    The turn at ``speed`` [m/s] over ground on a circle of ``radius`` [m] in calm water:
    u, v, tau_u, tau_r with the hull's accelerations zero and |(u, v)| = speed.
    """
    r = speed / radius

    def residual(x):
        u, v, tau_u, tau_r = x
        return [*hull_accelerations(hull, u, v, r, tau_u, tau_r), math.hypot(u, v) - speed]

    guess = [speed, 0.0, hull.damping(speed, 0.0, 0.0)[0], hull.damping(0.0, 0.0, r)[2]]
    u, v, tau_u, tau_r = fsolve(residual, guess)
    return float(tau_u), float(tau_r)


def job(spec: dict) -> dict:
    """Run one target; return its numbers (a worker's function)."""
    out = dict(spec)
    try:
        data = scenario(spec['vessel'], spec['path'], spec['current'])
    except ConfigError as exc:
        return {**out, 'status': 'refused', 'reason': str(exc)}
    if spec['path'] == 'circle':
        v = load_vessel(spec['vessel'])
        tau_u, tau_r = steady_turn_need(v.hull, data['path']['speed'], data['path']['radius'])
        if abs(tau_u) > v.limits.tau_u_max or abs(tau_r) > v.limits.tau_r_max:
            return {**out, 'status': 'infeasible', 'reason': (
                f'the steady turn on a {data["path"]["radius"]:.3g} m circle at '
                f'{data["path"]["speed"]:g} m/s needs {tau_u:.1f} N and {tau_r:.1f} N m, beyond '
                f'the limits of {v.limits.tau_u_max:g} N and {v.limits.tau_r_max:g} N m')}
    sc, traj, failed = run_offline(data)
    if failed:
        return {**out, 'status': 'refused' if sc is None else 'failed',
                'reason': failed['reason']}
    after = traj.t >= AFTER
    ref = traj.position_error[after]
    geo = path_distance(traj.state[after, :2], sc.path, sc.duration)
    return {**out, 'status': 'ok', 'reference_max_m': float(ref.max()),
            'reference_median_m': float(np.median(ref)), 'path_max_m': float(geo.max()),
            'saturated_share': float(traj.saturated.mean())}


def jobs(vessels=None) -> list:
    """Return every (vessel, path, current) of the targets."""
    return [{'vessel': v, 'path': p, 'current': c} for v in (vessels or library())
            for p in PATHS for c in CURRENTS]


def table_lines(rows: list) -> list:
    """Return the printed table of the results."""
    lines = [f'  vessel       path    current   largest / median distance to the reference '
             f'after {AFTER:g} s, largest to the path, saturated']
    for r in rows:
        head = f'  {r["vessel"]:<12} {r["path"]:<7} {r["current"]:>4g} m/s  '
        if r['status'] != 'ok':
            lines.append(head + f'{r["status"]}: {r["reason"]}')
        else:
            lines.append(head + f'{r["reference_max_m"]:.3g} / {r["reference_median_m"]:.3g} m, '
                         f'{r["path_max_m"]:.3g} m, {100 * r["saturated_share"]:.0f} %')
    return lines
