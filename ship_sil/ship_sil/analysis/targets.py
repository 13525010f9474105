"""The robust law against its targets, measured through the offline closed loop (no ROS).

``python scripts/robust_targets.py`` prints what this module measures; each section returns
plain numbers and its checks (what, the measured value, the target, PASS or FAIL). It is a
measurement: a missed target is reported, never raised. Every run is a scenario of the
robust law (``controller: {law: robust}``) through :func:`ship_sil.run.closed_loop.simulate`
(the SIL's cores), one call per run, on a local process pool of ``workers``:

* ``speed``: straight lines (path kind ``line``, heading 0) at :data:`SPEEDS`, the ship
  started :data:`SPEED_OFFSET` m to the right of the line's start (y < 0), heading along it
  at the line's speed, the reference in sway equilibrium, for :data:`SPEED_DURATION` s (one
  sample more, so the last is at 200 s): the cross-track error (signed distance to the line)
  at the end and its decay rate (:func:`decay_rate`);
* ``capture``: starts :data:`CAPTURE_DISTANCES` m off a line and a circle at
  :data:`CAPTURE_SPEED` and off ``scenarios/harbour_route.yaml`` (to the right of the line's
  and of the route's first leg at their start, i.e. south; radially outward of the circle's
  start), with the headings :data:`CAPTURE_HEADINGS_DEG` and the path's speed, for 120 s +
  distance / speed + 60 s (the route at least its own duration): from when the ship stays
  within :data:`CAPTURE_RADIUS` of the geometric path (:func:`path_distance`), how far from
  it it gets, and its distance to the time-parametrised reference at the end;
* ``campaign``: the runs of each of :data:`CAMPAIGNS` exactly as
  :func:`ship_sil.campaign.spec.expand` makes them (scenario and seed), each through
  simulate() once: the campaign's metrics and verdict (:mod:`ship_sil.campaign.runs`), and
  per run the largest true yaw rate and the law's demands before the limits
  (Diagnostics.tau_u, tau_r: Trajectory.diag columns 13 and 14). What a surge limit
  allows is measured on the unlimited campaign's runs (the same draws as the limited
  campaigns'): :func:`surge_deficit`, the distance a ship held to the limit must fall behind
  a reference that needs the thrust the unlimited law commands there;
* ``noise``: the raw yaw demand of the unlimited campaign's runs after ``steady_after``
  against the same runs with every odometry noise zero;
* ``wind``: the paper's scenario for 300 s in a 0.01 m/s current and an 8 m/s wind towards
  the same direction, 8 directions: the heading's largest difference from the planner's
  heading after 100 s, and :func:`wind_heading_need`, about the least such difference with
  which the unactuated sway can balance the wind's beam load on the planner's path (where it
  exceeds the target by WIND_NEED_MARGIN, a miss is reported INFEASIBLE: missed, and not
  counted as a pass);
* ``calm``: the settling times of the ``paper`` and ``paper_drag`` scenarios, as
  :func:`ship_sil.analysis.metrics.metrics` computes them.
"""

from concurrent.futures import ProcessPoolExecutor
import functools
import hashlib
import json
import math
import multiprocessing
from pathlib import Path
import subprocess
import time

import numpy as np
from ship_controller.robust import yaw_bounds
from ship_core.config import ConfigError
from ship_planner.paths import path_from_dict
from ship_planner.planner import PlannerError, sample_path
from ship_plant.plant import Diverged
from ship_sil.analysis.metrics import metrics
from ship_sil.analysis.offline import run_of_trajectory
from ship_sil.analysis.tracking import settling_time
from ship_sil.campaign.runs import metrics_of, verdict, VERDICTS
from ship_sil.campaign.spec import expand, load_spec
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[3]
SECTIONS = ('speed', 'capture', 'campaign', 'noise', 'wind', 'calm')

SPEEDS = (0.3, 1.0, 1.5, 2.0, 3.0)  # [m/s]
SPEED_OFFSET = 0.5  # [m] to the right of the line
SPEED_DURATION = 200.0  # [s]
CROSS_TRACK_MAX = 0.05  # [m] at the end
DECAY_MIN = 0.02  # [1/s]
DECAY_BAND = (1e-4, 0.4)  # [m]: the fit's window, on the error's envelope

CAPTURE_PATHS = ('line', 'circle', 'route')
CAPTURE_DISTANCES = (20.0, 50.0, 200.0)  # [m]
CAPTURE_HEADINGS_DEG = (0, 45, 90, 135, 180, 225, 270, 315)
CAPTURE_SPEED = 1.0  # [m/s] of the line and the circle
CIRCLE_RADIUS = 25.0  # [m]
ROUTE_FILE = ROOT / 'scenarios' / 'harbour_route.yaml'
CAPTURE_RADIUS = 0.25  # [m] from the geometric path
CAPTURE_BASE = 120.0  # [s]: within CAPTURE_RADIUS by CAPTURE_BASE + distance / speed
CAPTURE_MARGIN = 60.0  # [s] simulated beyond that deadline
OVERSHOOT = 10.0  # [m]: never farther from the path than the start distance plus this
TRACK_EVERY = 10  # a figure's track keeps every 10th sample (5 Hz)
PATH_SPACING = 0.1  # [s] between the samples of a route's polyline (sample_path caps it)

CAMPAIGN_DIR = ROOT / 'campaigns'
UNLIMITED = 'robustness_robust'
#: The campaigns and their targets: below (runs of 100 whose largest position error after
#: steady_after is below BELOW), median [m] of that error, none_bad (no run diverged,
#: unstable or lost). Every campaign with a yaw-moment limit also has the raw demand target.
CAMPAIGNS = {
    UNLIMITED: {'below': 98, 'median': 0.03},
    'robustness_robust_saturated': {'below': 95},
    'robustness_robust_yaw40': {'none_bad': True},
    'robustness_robust_surge100': {'none_bad': True},
}
BELOW = 0.25  # [m]
#: The thrust a run's reference needs: the unlimited run's surge command, averaged over this
#: window [s] (the odometry noise's share averages out).
NEED_WINDOW = 2.0
RAW_FACTOR = 2.0  # the law's raw yaw demand at most this times tau_r_max

#: The campaign whose surge limit is checked against the unlimited runs' thrust need.
SURGE_NEED = 'robustness_robust_saturated'


def _surge_limit(name: str) -> float:
    """Return the surge-force limit [N] of a campaign in campaigns/."""
    spec = load_spec(CAMPAIGN_DIR / f'{name}.yaml')
    return float(spec['scenario'].get('limits', {}).get('tau_u_max', math.inf))


NOISE_FIELDS = ('position_sigma', 'heading_sigma', 'velocity_sigma', 'yaw_rate_sigma')
NOISE_RATIO_MAX = 3.0

WIND_DIRECTIONS_DEG = (0, 45, 90, 135, 180, 225, 270, 315)
WIND_SPEED = 8.0  # [m/s]
WIND_CURRENT = 0.01  # [m/s]
WIND_DURATION = 300.0  # [s]
WIND_AFTER = 100.0  # [s]
WIND_HEADING_MAX = 0.5  # [rad]
#: A missed wind target counts as infeasible only where wind_heading_need exceeds it by this
#: [rad]: the need is quasi-steady, and the sway's inertia lets a transient beat it slightly
#: (measured 2026-12-23: 0.553 rad held where the need is 0.568 rad, wind towards 180 deg).
WIND_NEED_MARGIN = 0.25

#: Calm water: scenario -> (position settling [s], heading settling [s]) to keep.
CALM = {'paper': (24.8, 1.26), 'paper_drag': (24.8, 1.26)}
CALM_SLACK = 0.10  # no slower by more than this share


# --- geometry -------------------------------------------------------------------------------

def distance_to_polyline(points, vertices, block: int = 200_000) -> np.ndarray:
    """Return the distance [m] of every point (N, 2) to the polyline through vertices (M, 2).

    The smallest distance to any of its segments (to the vertex for one vertex), in blocks of
    about ``block`` point-segment pairs.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    v = np.atleast_2d(np.asarray(vertices, dtype=float))
    if len(v) == 1:
        return np.hypot(p[:, 0] - v[0, 0], p[:, 1] - v[0, 1])
    ax, ay = v[:-1, 0], v[:-1, 1]
    dx, dy = np.diff(v[:, 0]), np.diff(v[:, 1])
    dd = dx * dx + dy * dy
    inv = np.where(dd > 0.0, 1.0 / np.where(dd > 0.0, dd, 1.0), 0.0)  # 0: a point segment
    out = np.empty(len(p))
    n = max(1, block // len(ax))
    for i in range(0, len(p), n):
        wx, wy = p[i:i + n, 0, None] - ax, p[i:i + n, 1, None] - ay
        s = np.clip((wx * dx + wy * dy) * inv, 0.0, 1.0)
        wx -= s * dx
        wy -= s * dy
        out[i:i + n] = np.sqrt(np.min(wx * wx + wy * wy, axis=1))
    return out


def line_cross_track(points, path) -> np.ndarray:
    """Return the signed distance [m] of points (N, 2) to a Line path (positive: its left)."""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    c, s = math.cos(path.heading), math.sin(path.heading)
    return -(p[:, 0] - path.x0) * s + (p[:, 1] - path.y0) * c


def path_polyline(path, duration: float) -> np.ndarray:
    """Return the (x, y) of the path's samples over [0, duration] (the planner's sample_path)."""
    return np.array(sample_path(path, duration, PATH_SPACING))[:, 1:3]


def path_distance(points, path, duration: float) -> np.ndarray:
    """Return the distance [m] of points (N, 2) to the geometric path.

    A line: to the whole straight line; a circle: to the whole circle; any other path (a
    route): to the polyline of its samples over [0, duration] (:func:`path_polyline`).
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if path.kind == 'line':
        return np.abs(line_cross_track(p, path))
    if path.kind == 'circle':
        return np.abs(np.hypot(p[:, 0] - path.center_x, p[:, 1] - path.center_y) - path.radius)
    return distance_to_polyline(p, path_polyline(path, duration))


def decay_rate(t, err, band=DECAY_BAND) -> tuple:
    """Return (rate [1/s], t_start, t_end) of an error's decay; NaN if it has no window.

    The rate is minus the slope of a least-squares line through log(envelope) over the
    samples where the envelope is within band, the envelope being the largest |err| from each
    time on (non-increasing, so the window is one interval and zero crossings of a signed
    error do not count as decay).
    """
    t = np.asarray(t, dtype=float)
    env = np.maximum.accumulate(np.abs(np.asarray(err, dtype=float))[::-1])[::-1]
    inside = (env >= band[0]) & (env <= band[1])
    if np.count_nonzero(inside) < 2:
        return math.nan, math.nan, math.nan
    tw = t[inside]
    slope = np.polyfit(tw, np.log(env[inside]), 1)[0]
    return float(-slope), float(tw[0]), float(tw[-1])


# --- scenarios --------------------------------------------------------------------------------

def robust_controller(gains: dict = None) -> dict:
    """Return the scenario's controller mapping: the robust law (with gains, if given)."""
    return {'law': 'robust', 'robust': dict(gains or {})}


def with_gains(data: dict, gains: dict = None) -> dict:
    """Return a copy of a full scenario mapping with the robust law's gains overridden."""
    data = json.loads(json.dumps(data))
    if gains:
        c = dict(data.get('controller') or {})
        c['robust'] = {**(c.get('robust') or {}), **gains}
        data['controller'] = c
    return data


def _name(*parts) -> str:
    return '_'.join(f'{p:g}' if isinstance(p, float) else str(p) for p in parts).replace('.', 'p')


def speed_scenario(speed: float, gains: dict = None) -> dict:
    """Return the speed sweep's scenario mapping of one line speed [m/s]."""
    return {'base': 'paper', 'name': _name('speed', float(speed)), 'duration': SPEED_DURATION,
            'path': {'kind': 'line', 'speed': speed, 'heading': 0.0, 'x0': 0.0, 'y0': 0.0},
            'reference_initial': {'equilibrium': True},
            'initial_state': {'x': 0.0, 'y': -SPEED_OFFSET, 'psi': 0.0, 'u': speed, 'v': 0.0,
                              'r': 0.0},
            'controller': robust_controller(gains)}


@functools.lru_cache(maxsize=1)
def _route_base() -> tuple:
    """Return the route scenario's (mapping, first waypoint, first leg's heading, speed, duration).

    Built once per process (its checks fly the whole route).
    """
    base = load_scenario(str(ROUTE_FILE))
    route = base.path.route
    return base.to_dict(), route.points[0], route.leg_headings[0], route.speed, base.duration


def capture_scenario(kind: str, distance: float, heading_deg: float,
                     gains: dict = None) -> tuple:
    """Return (scenario mapping, deadline [s]) of one capture run.

    kind: line, circle or route; the start distance [m] off the path's start (to the right of
    the line and of the route's first leg, radially outward of the circle); the ship's
    initial heading [deg, from +x], at the path's speed.
    """
    psi = math.radians(heading_deg)
    if kind == 'route':
        base, (x0, y0), h, speed, floor = _route_base()
        x, y = x0 + distance * math.sin(h), y0 - distance * math.cos(h)
        data = with_gains(base, gains)
        if data['controller']['law'] != 'robust':
            data['controller'] = {**data['controller'], 'law': 'robust'}
    else:
        speed = CAPTURE_SPEED
        if kind == 'line':
            path = {'kind': 'line', 'speed': speed, 'heading': 0.0, 'x0': 0.0, 'y0': 0.0}
            x, y = 0.0, -distance
        elif kind == 'circle':
            path = {'kind': 'circle', 'radius': CIRCLE_RADIUS, 'speed': speed,
                    'center_x': 0.0, 'center_y': 0.0, 'phase': 0.0}
            x, y = CIRCLE_RADIUS + distance, 0.0
        else:
            raise ValueError(f'capture: unknown path {kind!r}; use one of {CAPTURE_PATHS}')
        data = {'base': 'paper', 'path': path, 'reference_initial': {'equilibrium': True},
                'controller': robust_controller(gains)}
        floor = 0.0
    deadline = CAPTURE_BASE + distance / speed
    need = deadline + CAPTURE_MARGIN  # a route runs to its end (duration: auto), not beyond
    data['duration'] = floor if need <= floor else float(math.ceil(need))
    data['name'] = _name('capture', kind, float(distance), int(heading_deg))
    data['initial_state'] = {'x': x, 'y': y, 'psi': psi, 'u': speed, 'v': 0.0, 'r': 0.0}
    return data, deadline


def wind_scenario(direction_deg: float, gains: dict = None) -> dict:
    """Return the wind test's scenario: current and wind towards the same direction [deg]."""
    a = math.radians(direction_deg)
    return {'base': 'paper', 'name': _name('wind', int(direction_deg)),
            'duration': WIND_DURATION, 'controller': robust_controller(gains),
            'disturbance': {'current': {'speed': WIND_CURRENT, 'direction': a},
                            'wind': {'speed': WIND_SPEED, 'direction': a}}}


def campaign_runs(name: str, gains: dict = None) -> tuple:
    """Return (spec, spec file, runs) of a campaign in campaigns/, as the campaign expands it.

    Each run: {'id', 'overrides', 'scenario' (a full mapping, seed included)}; gains
    override the robust law's in every run.
    """
    path = CAMPAIGN_DIR / f'{name}.yaml'
    spec = load_spec(path)
    runs = expand(spec, path.resolve().parent)
    for r in runs:
        r['scenario'] = with_gains(r['scenario'], gains)
    return spec, path, runs


def noise_free(data: dict) -> dict:
    """Return a copy of a full scenario mapping with every odometry noise zero."""
    data = json.loads(json.dumps(data))
    data['odometry'] = {**data.get('odometry', {}), **dict.fromkeys(NOISE_FIELDS, 0.0)}
    return data


# --- one run, on a worker ---------------------------------------------------------------------

def run_offline(data: dict, extra_steps: int = 0) -> tuple:
    """Return (scenario, trajectory, None), or (scenario or None, None, failure)."""
    try:
        scenario = scenario_from_dict(data)
    except ConfigError as exc:
        return None, None, {'status': 'failed', 'reason': f'scenario: {exc}', 'diverged': False}
    try:
        return scenario, simulate(scenario, scenario.steps + extra_steps), None
    except (Diverged, PlannerError) as exc:
        return scenario, None, {'status': 'failed', 'reason': str(exc),
                                'diverged': isinstance(exc, Diverged)}


def _nanmax_abs(a) -> float:
    a = np.abs(np.asarray(a, dtype=float))
    a = a[np.isfinite(a)]
    return float(a.max()) if len(a) else math.nan


def speed_job(job: dict) -> dict:
    """Run one line speed of the sweep; return its numbers."""
    v = job['speed']
    scenario, traj, failed = run_offline(speed_scenario(v, job.get('gains')), extra_steps=1)
    out = {'speed': v}
    if failed:
        return {**out, **failed}
    cross = line_cross_track(traj.state[:, :2], scenario.path)
    rate, t0, t1 = decay_rate(traj.t, cross)
    return {**out, 'status': 'ok', 't_end': float(traj.t[-1]),
            'cross_track_end_m': float(abs(cross[-1])),
            'cross_track_max_after_50s_m': _nanmax_abs(cross[traj.t >= 50.0]),
            'decay_rate_per_s': rate, 'decay_window_s': [t0, t1],
            'reference_distance_end_m': float(traj.position_error[-1])}


def capture_job(job: dict) -> dict:
    """Run one capture start; return its numbers (and a thinned track for the figure).

    job: path, distance, heading_deg, gains; duration [s] shortens the run (for tests).
    """
    kind, d, h = job['path'], job['distance'], job['heading_deg']
    data, deadline = capture_scenario(kind, d, h, job.get('gains'))
    if job.get('duration'):
        data['duration'] = float(job['duration'])
    out = {'path': kind, 'distance_m': d, 'heading_deg': h, 'deadline_s': deadline,
           'duration_s': data['duration']}
    scenario, traj, failed = run_offline(data)
    if failed:
        return {**out, **failed, 'pass': False}
    dist = path_distance(traj.state[:, :2], scenario.path, scenario.duration)
    within = settling_time(traj.t, dist, CAPTURE_RADIUS)
    worst = float(dist.max())
    ok_time, ok_far = bool(within <= deadline), bool(worst <= d + OVERSHOOT)
    return {**out, 'status': 'ok', 'within_from_s': within, 'max_distance_m': worst,
            'final_path_distance_m': float(dist[-1]),
            'final_reference_distance_m': float(traj.position_error[-1]),
            'pass_time': ok_time, 'pass_max': ok_far, 'pass': ok_time and ok_far,
            'track': traj.state[::TRACK_EVERY, :2].tolist() + [traj.state[-1, :2].tolist()]}


def surge_deficit(t, tau_u, d11: float, limit: float, after: float,
                  window: float = NEED_WINDOW) -> float:
    """Return how far [m] a ship whose surge force is held to limit must fall behind.

    tau_u: the surge force [N] a run that tracks its reference needs at times t (the
    unlimited law's command), averaged over window. Where its magnitude exceeds limit, a ship
    held to it moves (|tau_u| - limit) / d11 slower through the water (quasi-steady: the
    surge damping takes the difference) and falls behind; where it is below, it can catch up
    at (limit - |tau_u|) / d11 at most. The largest accumulated shortfall from t = after on
    (the ship on its reference at that time) is a lower bound of the distance behind for any
    law: this model's ship makes no surge force but its thrust.
    """
    t = np.asarray(t, dtype=float)
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    n = max(1, int(round(window / dt))) if dt > 0 else 1
    need = np.abs(np.convolve(np.asarray(tau_u, dtype=float), np.ones(n) / n, mode='same'))
    rate = (need - limit) / d11  # > 0: falling behind, < 0: the most it can catch up
    deficit = worst = 0.0
    for k in np.nonzero(t >= after)[0]:
        deficit = max(0.0, deficit + rate[k] * dt)
        worst = max(worst, deficit)
    return worst


def wind_heading_need(ref, params, current, wind, c_y: float, after: float,
                      step: int = 5, grid: int = 3601) -> float:
    """Return the least largest heading offset [rad] from the planner's that the sway allows.

    ref: the planner's reference rows (Trajectory.ref: t, x, y, psi, u, v, r, du, dv, ...);
    params: the plant's ShipParams; current (V_x, V_y) [m/s] and wind (W_x, W_y) [m/s] over
    ground, c_y the wind's sway load coefficient [N s^2/m^2] (plant.Wind.c_y). A ship on the
    reference at time t with heading psi and the planner's yaw rate r has the ground velocity
    P and acceleration P2 of the path, so its sway through the water v_rho = n . (P - V),
    its surge u_rho = c . (P - V) and its sway acceleration n . P2 - r u (c, n the hull's
    axes); it can hold the path only where its sway equation balances,

        m22 (n . P2 - r u) + d22 v_rho + m11 u_rho r = Y(psi),

    Y the wind's sway load (the plant's model: c_y |w| w_v, w the relative wind in the hull's
    frame); the sway has no actuator. The headings that balance it are the roots of that
    function of psi (found on a grid of grid headings); the one nearest the planner's heading
    is about the least offset any law can hold there (quasi-steady: a ship off the balance
    drifts across the path by the sway the difference accelerates, and the sway's inertia
    lets a short transient beat it slightly: WIND_NEED_MARGIN). The largest of it over the
    samples with t >= after (every step-th) is returned; pi where no heading balances.
    With no wind and no current the planner's own heading balances exactly (its sway
    equation), so the need is 0 up to the grid.
    """
    ref = np.asarray(ref, dtype=float)[::step]
    ref = ref[ref[:, 0] >= after]
    psi = np.linspace(-math.pi, math.pi, grid)
    c, s = np.cos(psi)[None, :], np.sin(psi)[None, :]
    pr, u, v, r, du, dv = (ref[:, i][:, None] for i in (3, 4, 5, 6, 7, 8))
    cr, sr = np.cos(pr), np.sin(pr)
    px, py = cr * u - sr * v, sr * u + cr * v  # the path's ground velocity P
    ax, ay = du - r * v, dv + r * u  # P2 in the planner's body frame, then in odom
    ax, ay = cr * ax - sr * ay, sr * ax + cr * ay
    wx, wy = px - current[0], py - current[1]  # the water's velocity relative to the hull
    u_rho, v_rho = c * wx + s * wy, -s * wx + c * wy
    u_g = c * px + s * py
    air_x, air_y = wind[0] - px, wind[1] - py  # the relative wind, odom
    uw, vw = c * air_x + s * air_y, -s * air_x + c * air_y
    balance = (params.m22 * (-s * ax + c * ay - r * u_g) + params.d22 * v_rho
               + params.m11 * u_rho * r - c_y * np.hypot(uw, vw) * vw)
    worst = 0.0
    for k in range(len(ref)):
        b = balance[k]
        i = np.nonzero(np.sign(b[:-1]) != np.sign(b[1:]))[0]
        if not len(i):
            return math.pi
        off = np.abs((psi[i] - ref[k, 3] + math.pi) % (2 * math.pi) - math.pi)
        worst = max(worst, float(off.min()))
    return worst


def campaign_job(job: dict) -> dict:
    """Run one campaign run; return its campaign metrics, verdict, yaw rate and raw demands.

    With job['surge_limit'] (a float [N]): also the run's surge_deficit at that limit.
    """
    scenario, traj, failed = run_offline(job['scenario'])
    out = {'id': job['id'], 'seed': job['scenario'].get('seed')}
    if failed:
        return {**out, **failed, 'verdict': 'failed'}
    task = {'bounds': job['bounds'], 'steady_after': job['steady_after']}
    m = metrics_of(run_of_trajectory(traj, scenario), task)
    v = verdict({'status': 'ok', 'metrics': m}, {'bounds': job['bounds'],
                                                 'lost_m': job['lost_m']})
    after = traj.t >= job['steady_after']
    raw_u, raw_r = traj.diag[:, 13], traj.diag[:, 14]
    late = raw_r[after]
    late = late[np.isfinite(late)]
    if job.get('surge_limit') is not None:
        out['surge_deficit_m'] = surge_deficit(traj.t, traj.cmd[:, 0],
                                               scenario.plant_model.d11, job['surge_limit'],
                                               job['steady_after'])
    return {**out, 'status': 'ok', 'reason': '', 'diverged': False, 'verdict': v,
            'metrics': m,
            'yaw_rate_max': _nanmax_abs(traj.state[:, 5]),
            'yaw_rate_max_after': _nanmax_abs(traj.state[after, 5]),
            'tau_u_raw_max': _nanmax_abs(raw_u), 'tau_r_raw_max': _nanmax_abs(raw_r),
            'tau_r_raw_max_after': _nanmax_abs(late),
            'tau_r_raw_rms_after': float(np.sqrt(np.mean(late ** 2))) if len(late) else math.nan,
            'tau_r_raw_median_abs_after': float(np.median(np.abs(late))) if len(late)
            else math.nan}


def _towards(speed: float, direction: float) -> tuple:
    """Return the odom-frame vector of a speed [m/s] towards direction [rad]."""
    return speed * math.cos(direction), speed * math.sin(direction)


def wind_job(job: dict) -> dict:
    """Run one direction of the wind test; return its numbers."""
    a = job['direction_deg']
    scenario, traj, failed = run_offline(wind_scenario(a, job.get('gains')))
    out = {'direction_deg': a}
    if failed:
        return {**out, **failed}
    after = traj.t >= WIND_AFTER
    wind = scenario.disturbance.wind
    need = wind_heading_need(traj.ref, scenario.plant_model,
                             _towards(scenario.disturbance.current.speed,
                                      scenario.disturbance.current.direction),
                             _towards(wind.speed, wind.direction), wind.c_y, WIND_AFTER)
    return {**out, 'status': 'ok', 'heading_need_rad': need,
            'planner_heading_max_after_rad': float(traj.heading_error[after].max()),
            'position_max_after_m': float(traj.position_error[after].max())}


def calm_job(job: dict) -> dict:
    """Run one calm-water scenario; return its settling times as the metrics compute them."""
    name = job['scenario']
    scenario, traj, failed = run_offline({'base': name, 'name': f'{name}_robust',
                                         'controller': robust_controller(job.get('gains'))})
    out = {'scenario': name}
    if failed:
        return {**out, **failed}
    m = metrics(run_of_trajectory(traj, scenario), transient=100.0)
    return {**out, 'status': 'ok', 'position_settling_s': m['position_settling_s'],
            'heading_settling_s': m['heading_settling_s'],
            # the same against the planner's heading (metrics may judge a crab heading)
            'planner_heading_settling_s': settling_time(traj.t, traj.heading_error, 0.05),
            'position_max_after_100s_m': m['after_transient']['position_max_m']}


def pool_map(fn, jobs: list, workers: int = 1, progress=None) -> list:
    """Return [fn(job)] in order, on a spawned process pool of workers (in this one for 1).

    progress(done, total), when given, is called after each result.
    """
    out = []
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            out.append(fn(job))
            if progress:
                progress(len(out), len(jobs))
        return out
    with ProcessPoolExecutor(max_workers=workers,
                             mp_context=multiprocessing.get_context('spawn')) as pool:
        for r in pool.map(fn, jobs):
            out.append(r)
            if progress:
                progress(len(out), len(jobs))
    return out


# --- sections -------------------------------------------------------------------------------

def _check(what: str, measured: str, target: str, ok: bool) -> dict:
    return {'what': what, 'measured': measured, 'target': target, 'pass': bool(ok)}


def _fmt(v, unit: str = '', digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return 'n/a'
    if isinstance(v, float) and math.isinf(v):
        return 'never'
    return f'{v:.{digits}g}' + (f' {unit}' if unit else '')


class Measurement:
    """The sections' measurements on one law (gains: robust-law gains to override, or None).

    Each section method returns {'checks': [...], ...numbers}; the unlimited campaign's runs
    are measured once for both ``campaign`` and ``noise``.
    """

    def __init__(self, workers: int = 1, out: Path = None, gains: dict = None, verify: int = 0,
                 progress=None):
        self.workers, self.gains, self.verify = max(1, int(workers)), gains, int(verify)
        self.out = Path(out) if out is not None else ROOT / 'out' / 'robust_targets'
        self.progress = progress
        self._campaign_results = {}

    def _map(self, label: str, fn, jobs: list) -> list:
        def tick(done, total):
            self.progress(label, done, total)
        return pool_map(fn, jobs, self.workers, tick if self.progress else None)

    def speed(self, speeds=SPEEDS) -> dict:
        """Measure the speed sweep."""
        rows = self._map('speed', speed_job, [{'speed': v, 'gains': self.gains} for v in speeds])
        checks = []
        for r in rows:
            v = r['speed']
            if r['status'] != 'ok':
                checks.append(_check(f'line at {v:g} m/s', f'failed: {r["reason"]}',
                                     'a run to the end', False))
                continue
            checks.append(_check(f'line at {v:g} m/s: cross-track error at {r["t_end"]:g} s',
                                 _fmt(r['cross_track_end_m'], 'm'), f'< {CROSS_TRACK_MAX:g} m',
                                 r['cross_track_end_m'] < CROSS_TRACK_MAX))
            t0, t1 = r['decay_window_s']
            checks.append(_check(f'line at {v:g} m/s: decay rate', f'{_fmt(r["decay_rate_per_s"])}'
                                 f' 1/s (fit over {_fmt(t0)}-{_fmt(t1)} s)',
                                 f'>= {DECAY_MIN:g} 1/s', r['decay_rate_per_s'] >= DECAY_MIN))
        return {'runs': rows, 'checks': checks}

    def capture(self, paths=CAPTURE_PATHS, distances=CAPTURE_DISTANCES,
                headings=CAPTURE_HEADINGS_DEG, figures: bool = True) -> dict:
        """Measure the captures; write a figure per path and distance into out."""
        jobs = [{'path': k, 'distance': float(d), 'heading_deg': h, 'gains': self.gains}
                for k in paths for d in distances for h in headings]
        rows = self._map('capture', capture_job, jobs)
        table, checks, files = [], [], []
        for k in paths:
            for d in distances:
                mine = [r for r in rows if r['path'] == k and r['distance_m'] == float(d)]
                ok = [r for r in mine if r['status'] == 'ok']
                n = sum(r['pass'] for r in mine)
                deadline = mine[0]['deadline_s']
                row = {'path': k, 'distance_m': float(d), 'deadline_s': deadline,
                       'passed': n, 'runs': len(mine), 'failed': len(mine) - len(ok),
                       'worst_within_from_s': max((r['within_from_s'] for r in ok),
                                                  default=math.nan),
                       'worst_max_distance_m': max((r['max_distance_m'] for r in ok),
                                                   default=math.nan),
                       'worst_final_reference_distance_m': max(
                           (r['final_reference_distance_m'] for r in ok), default=math.nan)}
                table.append(row)
                checks.append(_check(
                    f'{k}, {d:g} m off: runs within {CAPTURE_RADIUS:g} m for good by '
                    f'{deadline:g} s and never beyond {d + OVERSHOOT:g} m', f'{n}/{len(mine)}',
                    f'{len(mine)}/{len(mine)}', n == len(mine)))
                if figures:
                    files.append(str(capture_figure(k, d, mine, self.out, self.gains)))
        for r in rows:
            r.pop('track', None)
        return {'runs': rows, 'table': table, 'figures': files, 'checks': checks}

    def _campaign(self, name: str) -> tuple:
        """Return (spec, spec file, runs, results) of a campaign, measured once."""
        if name not in self._campaign_results:
            spec, path, runs = campaign_runs(name, self.gains)
            # The unlimited runs also measure what the limited campaigns' surge limit allows.
            limit = _surge_limit(SURGE_NEED) if name == UNLIMITED else None
            jobs = [{'id': r['id'], 'scenario': r['scenario'], 'bounds': spec['bounds'],
                     'steady_after': float(spec['steady_after']),
                     'lost_m': float(spec['lost_m']), 'surge_limit': limit} for r in runs]
            self._campaign_results[name] = (spec, path, runs,
                                            self._map(f'campaign {name}', campaign_job, jobs))
        return self._campaign_results[name]

    def campaign(self, names=tuple(CAMPAIGNS)) -> dict:
        """Measure the campaigns (and verify them against the SIL with verify > 0)."""
        out = {'campaigns': {}, 'checks': []}
        for name in names:
            spec, path, runs, results = self._campaign(name)
            s = campaign_summary(spec, runs, results)
            targets = CAMPAIGNS.get(name, {})
            n = s['runs']
            checks = []
            if 'below' in targets:
                checks.append(_check(f'{name}: runs below {BELOW:g} m', f'{s["below"]}/{n}',
                                     f'>= {targets["below"]}/{n}', s['below'] >= targets['below']))
            if 'median' in targets:
                checks.append(_check(f'{name}: median largest position error after '
                                     f'{spec["steady_after"]:g} s', _fmt(s['median_m'], 'm'),
                                     f'<= {targets["median"]:g} m',
                                     s['median_m'] <= targets['median']))
            if targets.get('none_bad'):
                bad = s['diverged'] + s['verdicts']['unstable'] + s['verdicts']['lost']
                checks.append(_check(f'{name}: diverged / unstable / lost runs',
                                     f'{s["diverged"]} / {s["verdicts"]["unstable"]} / '
                                     f'{s["verdicts"]["lost"]}', '0 / 0 / 0', bad == 0))
            first = scenario_from_dict(runs[0]['scenario'])  # the bound the law keeps
            bound = yaw_bounds(first.model, first.controller.robust, first.limits).rate
            checks.append(_check(f'{name}: largest true yaw rate / the yaw-rate bound',
                                 f'{_fmt(s["yaw_rate_max"], "rad/s")} / {bound:g} rad/s',
                                 f'<= {bound:g} rad/s', s['yaw_rate_max'] <= bound))
            if math.isfinite(s['tau_r_max']):
                raw = _fmt(s['tau_r_raw_max'], 'N m')
                checks.append(_check(f'{name}: largest raw yaw demand / tau_r_max',
                                     f'{_fmt(s["tau_r_raw_ratio"])} ({raw} against '
                                     f'{s["tau_r_max"]:g} N m)', f'<= {RAW_FACTOR:g}',
                                     s['tau_r_raw_ratio'] <= RAW_FACTOR))
            if name == SURGE_NEED:
                s['thrust_bound'] = self._thrust_bound(results, s['tau_u_max'])
            s['spec_file'] = str(path.relative_to(ROOT))
            s['verify'] = verify_hint(path, self.verify)
            if self.verify:
                s['verify_exit_code'] = verify_campaign(path, self.verify, self.workers,
                                                        self.out / 'campaigns' / name)
            s['checks'] = checks
            out['campaigns'][name] = {'summary': s, 'runs': results}
            out['checks'] += checks
        return out

    def _thrust_bound(self, results: list, limit: float) -> dict:
        """Return which runs the surge limit forbids: behind by BELOW m whatever the law."""
        unlimited = self._campaign(UNLIMITED)[3]
        behind = sorted(r['id'] for r in unlimited
                        if r.get('surge_deficit_m', 0.0) >= BELOW)
        mine = {r['id']: r for r in results}
        ok = [i for i in mine if i not in behind]
        below = sum(1 for i in ok if mine[i]['status'] == 'ok'
                    and mine[i]['metrics']['position_max_m'] < BELOW)
        return {'limit_n': limit, 'forbidden': behind,
                'deficits_m': {r['id']: r['surge_deficit_m'] for r in unlimited
                               if r['id'] in behind},
                'allowed_runs': len(ok), 'allowed_below': below}

    def noise(self) -> dict:
        """Measure the raw yaw demand of the unlimited campaign with and without noise."""
        spec, path, runs, noisy = self._campaign(UNLIMITED)
        jobs = [{'id': r['id'], 'scenario': noise_free(r['scenario']), 'bounds': spec['bounds'],
                 'steady_after': float(spec['steady_after']), 'lost_m': float(spec['lost_m'])}
                for r in runs]
        clean = self._map('noise-free', campaign_job, jobs)

        def med(results, key):
            v = [r[key] for r in results if r['status'] == 'ok' and math.isfinite(r[key])]
            return float(np.median(v)) if v else math.nan
        out = {'after_s': float(spec['steady_after']), 'runs': len(runs)}
        for key in ('tau_r_raw_rms_after', 'tau_r_raw_median_abs_after'):
            a, b = med(noisy, key), med(clean, key)
            out[key] = {'noisy': a, 'noise_free': b, 'ratio': a / b if b > 0 else math.inf}
        rms = out['tau_r_raw_rms_after']
        out['noise_free_runs'] = [{k: r.get(k) for k in ('id', 'status', 'reason', 'verdict',
                                                         'tau_r_raw_rms_after',
                                                         'tau_r_raw_median_abs_after')}
                                  for r in clean]
        out['checks'] = [_check(f'{UNLIMITED}: median over runs of the RMS of the raw yaw '
                                f'demand after {out["after_s"]:g} s, noisy / noise-free',
                                f'{_fmt(rms["ratio"])} ({_fmt(rms["noisy"], "N m")} / '
                                f'{_fmt(rms["noise_free"], "N m")})', f'<= {NOISE_RATIO_MAX:g}',
                                rms['ratio'] <= NOISE_RATIO_MAX)]
        return out

    def wind(self, directions=WIND_DIRECTIONS_DEG) -> dict:
        """Measure the wind test."""
        rows = self._map('wind', wind_job, [{'direction_deg': a, 'gains': self.gains}
                                            for a in directions])
        checks = []
        for r in rows:
            what = (f'current {WIND_CURRENT:g} m/s and wind {WIND_SPEED:g} m/s towards '
                    f'{r["direction_deg"]:g} deg: largest |wrap(psi - psi_planner)| after '
                    f'{WIND_AFTER:g} s')
            if r['status'] != 'ok':
                checks.append(_check(what, f'failed: {r["reason"]}', f'< {WIND_HEADING_MAX:g} '
                                     f'rad', False))
            else:
                v, need = r['planner_heading_max_after_rad'], r['heading_need_rad']
                check = _check(what, f'{_fmt(v, "rad")} (position error up to '
                               f'{_fmt(r["position_max_after_m"], "m")}; the sway balance '
                               f'needs about {_fmt(need, "rad")})',
                               f'< {WIND_HEADING_MAX:g} rad', v < WIND_HEADING_MAX)
                check['infeasible'] = need >= WIND_HEADING_MAX + WIND_NEED_MARGIN
                checks.append(check)
        return {'runs': rows, 'checks': checks}

    def calm(self, names=tuple(CALM)) -> dict:
        """Measure the calm-water settling times."""
        rows = self._map('calm', calm_job, [{'scenario': n, 'gains': self.gains}
                                            for n in names])
        checks = []
        for r in rows:
            pos, head = CALM[r['scenario']]
            if r['status'] != 'ok':
                checks.append(_check(f'{r["scenario"]}', f'failed: {r["reason"]}',
                                     'a run to the end', False))
                continue
            for what, key, ref, unit in (('position < 0.1 m from', 'position_settling_s', pos,
                                          's'),
                                         ('heading < 0.05 rad from', 'heading_settling_s', head,
                                          's')):
                bound = ref * (1.0 + CALM_SLACK)
                extra = (" (against the planner's heading: "
                         f'{_fmt(r["planner_heading_settling_s"], "s")})'
                         if key == 'heading_settling_s' else '')
                checks.append(_check(f'{r["scenario"]}: {what}', _fmt(r[key], unit) + extra,
                                     f'<= {bound:.4g} s ({ref:g} s + {CALM_SLACK:.0%})',
                                     r[key] <= bound))
        return {'runs': rows, 'checks': checks}


def campaign_summary(spec: dict, runs: list, results: list) -> dict:
    """Return a campaign's counts and extremes (a failed run's error counts as infinite)."""
    pos = np.array([r['metrics']['position_max_m'] if r['status'] == 'ok' else math.inf
                    for r in results], dtype=float)
    ok = [r for r in results if r['status'] == 'ok']
    limits = runs[0]['scenario'].get('limits', {}) if runs else {}
    tau_u_max = float(limits.get('tau_u_max', math.inf))
    tau_r_max = float(limits.get('tau_r_max', math.inf))

    def most(key):
        v = [r[key] for r in ok if math.isfinite(r[key])]
        return float(max(v)) if v else math.nan
    raw_r, raw_u = most('tau_r_raw_max'), most('tau_u_raw_max')
    return {
        'name': spec['name'], 'runs': len(results), 'steady_after_s': float(spec['steady_after']),
        'tau_u_max': tau_u_max, 'tau_r_max': tau_r_max,
        'below': int(np.sum(pos < BELOW)),
        'median_m': float(np.median(pos)) if len(pos) else math.nan,
        'max_m': float(np.max(pos)) if len(pos) else math.nan,
        'verdicts': {v: sum(1 for r in results if r['verdict'] == v) for v in VERDICTS},
        'diverged': sum(1 for r in results if r.get('diverged')),
        'failed_reasons': sorted({r['reason'] for r in results if r['status'] != 'ok'}),
        'yaw_rate_max': most('yaw_rate_max'), 'yaw_rate_max_after': most('yaw_rate_max_after'),
        'tau_r_raw_max': raw_r, 'tau_r_raw_max_after': most('tau_r_raw_max_after'),
        'tau_u_raw_max': raw_u,
        'tau_r_raw_ratio': raw_r / tau_r_max if math.isfinite(tau_r_max) else math.nan,
        'tau_u_raw_ratio': raw_u / tau_u_max if math.isfinite(tau_u_max) else math.nan,
    }


def verify_hint(spec_file: Path, n: int) -> str:
    """Return the command that verifies a campaign's worst runs against the full SIL."""
    rel = spec_file.relative_to(ROOT) if spec_file.is_relative_to(ROOT) else spec_file
    return f'python scripts/campaign.py {rel} --engine offline --verify {n or 5}'


def verify_campaign(spec_file: Path, n: int, workers: int, out: Path) -> int:
    """Run the campaign CLI offline with --verify n (afresh, in out); return its exit code.

    The CLI runs the spec as it is (without gains overridden here).
    """
    from ship_sil.campaign.cli import main
    return main([str(spec_file), '--engine', 'offline', '--verify', str(n), '--workers',
                 str(workers), '--out', str(out), '--overwrite', '--no-figures'])


# --- figure, report, provenance -------------------------------------------------------------

def capture_figure(kind: str, distance: float, rows: list, out: Path, gains: dict = None) -> Path:
    """Draw the tracks of one path and start distance from every heading; return the PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    data, _ = capture_scenario(kind, distance, 0.0, gains)
    poly = path_polyline(path_from_dict(data['path']), data['duration'])
    fig, ax = plt.subplots(figsize=(8.0, 7.0), dpi=100)
    ax.plot(poly[:, 0], poly[:, 1], color='black', lw=2.0, label='path', zorder=3)
    colours = plt.get_cmap('tab10')
    for i, r in enumerate(sorted(rows, key=lambda r: r['heading_deg'])):
        c = colours(i % 10)
        if r['status'] != 'ok':
            ax.plot([], [], color=c, label=f'{r["heading_deg"]:g} deg: failed')
            continue
        track = np.asarray(r['track'])
        label = (f'{r["heading_deg"]:g} deg: within {CAPTURE_RADIUS:g} m from '
                 f'{_fmt(r["within_from_s"], "s")}, max {r["max_distance_m"]:.3g} m')
        ax.plot(track[:, 0], track[:, 1], color=c, lw=1.0, label=label)
        ax.plot(track[0, 0], track[0, 1], 'o', color=c, ms=4)
    n = sum(r['pass'] for r in rows)
    ax.set_title(f'Robust law: capture of the {kind} from {distance:g} m off, 8 headings '
                 f'({n}/{len(rows)} pass)')
    ax.set_xlabel('x [m] (east)')
    ax.set_ylabel('y [m] (north)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc='best')
    out.mkdir(parents=True, exist_ok=True)
    path = out / f'capture_{kind}_{distance:g}.png'
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def verdict_word(check: dict) -> str:
    """Return PASS, FAIL, or INFEASIBLE for a missed target that no law can meet."""
    if check['pass']:
        return 'PASS'
    return 'INFEASIBLE' if check.get('infeasible') else 'FAIL'


def report_lines(section: str, result: dict) -> list:
    """Return the printed lines of a section: its table (where it has one) and its checks."""
    lines = []
    if section == 'speed':
        lines.append('  speed [m/s]  cross-track at end [m]  decay rate [1/s]  fit window [s]')
        for r in result['runs']:
            if r['status'] != 'ok':
                lines.append(f'  {r["speed"]:>11g}  failed: {r["reason"]}')
            else:
                t0, t1 = r['decay_window_s']
                lines.append(f'  {r["speed"]:>11g}  {_fmt(r["cross_track_end_m"]):>22}  '
                             f'{_fmt(r["decay_rate_per_s"]):>16}  {_fmt(t0)}-{_fmt(t1)}')
    elif section == 'capture':
        lines.append('  path    start [m]  pass  deadline [s]  worst within-from [s]  '
                     'worst max dist [m]  worst final ref dist [m]')
        for t in result['table']:
            lines.append(f'  {t["path"]:<7} {t["distance_m"]:>9g}  {t["passed"]}/{t["runs"]}  '
                         f'{t["deadline_s"]:>12g}  {_fmt(t["worst_within_from_s"]):>21}  '
                         f'{_fmt(t["worst_max_distance_m"]):>18}  '
                         f'{_fmt(t["worst_final_reference_distance_m"]):>24}')
        for r in result['runs']:
            if not r['pass']:
                why = (f'failed: {r["reason"]}' if r['status'] != 'ok' else
                       f'within {CAPTURE_RADIUS:g} m from {_fmt(r["within_from_s"], "s")} '
                       f'(deadline {r["deadline_s"]:g} s), max {_fmt(r["max_distance_m"], "m")}'
                       f' (bound {r["distance_m"] + OVERSHOOT:g} m)')
                lines.append(f'    FAIL {r["path"]} {r["distance_m"]:g} m heading '
                             f'{r["heading_deg"]:g} deg: {why}')
        lines += [f'  figure: {f}' for f in result['figures']]
    elif section == 'campaign':
        for name, c in result['campaigns'].items():
            s = c['summary']
            lim = ', '.join(f'{k} {s[k]:g}' for k in ('tau_u_max', 'tau_r_max')
                            if math.isfinite(s[k])) or 'none'
            v = s['verdicts']
            lines.append(f'  {name} ({s["runs"]} runs, limits: {lim}):')
            lines.append(f'    below {BELOW:g} m: {s["below"]}/{s["runs"]}; largest position '
                         f'error after {s["steady_after_s"]:g} s: median '
                         f'{_fmt(s["median_m"], "m")}, max {_fmt(s["max_m"], "m")}')
            lines.append('    verdicts: ' + ', '.join(f'{k} {n}' for k, n in v.items())
                         + f'; diverged {s["diverged"]}, unstable {v["unstable"]}, lost '
                         f'{v["lost"]}')
            for why in s['failed_reasons'][:3]:
                lines.append(f'    failed: {why}')
            ratio_r = (f' = {_fmt(s["tau_r_raw_ratio"])} x tau_r_max'
                       if math.isfinite(s['tau_r_max']) else ' (no yaw limit)')
            ratio_u = (f' = {_fmt(s["tau_u_raw_ratio"])} x tau_u_max'
                       if math.isfinite(s['tau_u_max']) else ' (no surge limit)')
            lines.append(f'    largest true |r|: {_fmt(s["yaw_rate_max"], "rad/s")} (after '
                         f'{s["steady_after_s"]:g} s: {_fmt(s["yaw_rate_max_after"], "rad/s")})')
            lines.append(f'    largest raw tau_r: {_fmt(s["tau_r_raw_max"], "N m")}{ratio_r} '
                         f'(after {s["steady_after_s"]:g} s: '
                         f'{_fmt(s["tau_r_raw_max_after"], "N m")}); largest raw tau_u: '
                         f'{_fmt(s["tau_u_raw_max"], "N")}{ratio_u}')
            tb = s.get('thrust_bound')
            if tb is not None:
                which = ', '.join(f'{i} ({_fmt(tb["deficits_m"][i], "m")})'
                                  for i in tb['forbidden']) or 'none'
                lines.append(f'    runs whose reference needs more than {tb["limit_n"]:g} N '
                             f'long enough to fall {BELOW:g} m behind whatever the law (the '
                             f'unlimited runs\' surge command): {len(tb["forbidden"])}: '
                             f'{which}; below {BELOW:g} m among the others: '
                             f'{tb["allowed_below"]}/{tb["allowed_runs"]}')
            if 'verify_exit_code' in s:
                lines.append(f'    verify against the SIL: exit {s["verify_exit_code"]} '
                             f'({s["verify"]})')
            else:
                lines.append(f'    verify against the SIL: {s["verify"]}')
    elif section == 'noise':
        for key, what in (('tau_r_raw_rms_after', 'RMS over t >= {a:g} s'),
                          ('tau_r_raw_median_abs_after', 'median of |tau_r raw| over t >= '
                           '{a:g} s')):
            d = result[key]
            lines.append(f'  per run {what.format(a=result["after_s"])}, median over runs: '
                         f'noisy {_fmt(d["noisy"], "N m")}, noise-free '
                         f'{_fmt(d["noise_free"], "N m")}, ratio {_fmt(d["ratio"])}')
    lines += [f'  {verdict_word(c)}  {c["what"]}: {c["measured"]} (target {c["target"]})'
              for c in result['checks']]
    return lines


def provenance() -> dict:
    """Return when and on which state of the working tree the measurement ran."""
    def git(*args):
        try:
            return subprocess.run(['git', *args], cwd=ROOT, capture_output=True, text=True,
                                  timeout=30).stdout.rstrip()
        except OSError:
            return ''
    law = ROOT / 'ship_controller' / 'ship_controller' / 'robust.py'
    return {'time_utc': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
            'git_head': git('rev-parse', 'HEAD'),
            'modified': git('status', '--porcelain').splitlines(),
            'robust_py_sha256': hashlib.sha256(law.read_bytes()).hexdigest()}


def _plain(value):
    """Return value as standard JSON data (non-finite numbers as the strings inf, nan)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else ('nan' if math.isnan(v) else
                                           ('inf' if v > 0 else '-inf'))
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_json(path: Path, data: dict) -> Path:
    """Write data as indented standard JSON (atomically); return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix('.json.tmp')
    tmp.write_text(json.dumps(_plain(data), indent=1) + '\n')
    tmp.replace(path)
    return path
