"""Missions without ROS: fly-by and fly-over turns, the stop, and what the ship reached.

The geometry is ship_planner.route's; the reached and coverage logic ship_sil.analysis.mission's;
the closed loop the offline engine's (ship_sil.run.closed_loop, what the SIL reproduces).
"""

import math
from pathlib import Path

import numpy as np
import pytest
from ship_core.config import ConfigError
from ship_planner.paths import path_from_dict, Survey
from ship_planner.route import closest_approach, FlyOver, Route, Turn
from ship_sil.analysis.metrics import Run
from ship_sil.analysis.mission import legs_line, mission_metrics, survey_coverage, \
    waypoint_passes
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parent.parent


def turn_route(degrees, leg=80.0):
    """Return the points of a route with one turn of degrees (to the left) at (leg, 0)."""
    a = math.radians(degrees)
    return [[0.0, 0.0], [leg, 0.0], [leg + leg * math.cos(a), leg * math.sin(a)]]


def distance_to_track(xy, point):
    return float(np.hypot(xy[:, 0] - point[0], xy[:, 1] - point[1]).min())


def sampled(route, t_end=None, n=20001):
    ts = np.linspace(0.0, route.end if t_end is None else t_end, n)
    return ts, np.array([route.derivatives(t) for t in ts])


@pytest.mark.parametrize('degrees,expected', [(90, 4.96), (120, 12.0), (150, 34.7),
                                              (170, 127.0), (175, 267.0)])
def test_a_fly_by_turn_passes_its_waypoint_farther_the_sharper_it_is(degrees, expected):
    turn = Turn(math.radians(degrees), 10.0)
    miss = closest_approach(math.radians(degrees), 10.0)
    assert abs(miss - expected) < 0.006 * expected, miss
    # Independently: the nearest of 20001 samples of the turn to the waypoint at (d, 0).
    sigmas = np.linspace(0.0, turn.length, 20001)
    xy = np.array([turn.position(s) for s in sigmas])
    assert abs(distance_to_track(xy, (turn.corner, 0.0)) - miss) < 1e-3
    assert abs(closest_approach(math.radians(degrees), 5.0) - miss / 2) < 1e-9


@pytest.mark.parametrize('degrees', [10.0, 45.0, 90.0, 135.0, 150.0, 170.0, 175.0, 180.0,
                                     -90.0, -170.0])
def test_a_fly_over_turn_goes_through_its_waypoint_and_rejoins_the_outgoing_leg(degrees):
    radius = 10.0
    points = turn_route(degrees) if degrees > 0 else [[x, -y] for x, y in turn_route(-degrees)]
    route = Route(points, 1.0, radius, turns=['fly_by', 'fly_over', 'fly_by'])
    ts, d = sampled(route)
    xy = d[:, [0, 4]]
    step = np.hypot(*np.diff(xy, axis=0).T).max()
    assert distance_to_track(xy, points[1]) < 0.5 * step + 1e-9  # through it
    assert distance_to_track(xy, points[2]) < 0.01 * math.exp(-1.9)
    # Curvature and its slope: bounded by the smallest radius, continuous (no jump between
    # neighbouring samples 2 cm apart beyond what the slope allows).
    vp = np.hypot(d[:, 1], d[:, 5])
    kappa = (d[:, 1] * d[:, 6] - d[:, 5] * d[:, 2]) / vp ** 3
    assert np.abs(kappa).max() <= 1.0 / radius + 1e-9
    assert np.abs(np.diff(kappa)).max() <= 2.0 / radius ** 2 * 1.0 * (ts[1] - ts[0]) * 1.01
    # After the turn the path is on the outgoing leg's line, heading along it.
    fly = FlyOver(math.radians(degrees), radius)
    a = math.radians(degrees)
    after = ts * 0.0 + np.array([route.arc(t)[0] for t in ts]) > route._pieces[3].s0
    across = np.abs(-(xy[after, 0] - points[1][0]) * math.sin(a)
                    + (xy[after, 1] - points[1][1]) * math.cos(a))
    along = (xy[after, 0] - points[1][0]) * math.cos(a) + (xy[after, 1] - points[1][1]) * \
        math.sin(a)
    assert after.sum() > 1000 and abs(along.min() - fly.rejoin) < 0.05
    assert max(across) < 1e-9
    # The second part turns back by delta: a U-turn needs 51 deg of overshoot.
    if abs(degrees) == 180.0:
        assert abs(abs(math.degrees(fly.delta)) - 51.0) < 0.05 and abs(fly.rejoin - 18.6) < 0.05


def test_the_stop_decays_no_faster_than_its_rate_and_ends_at_the_last_waypoint():
    route = path_from_dict({'kind': 'waypoints', 'points': [[0, 0], [100, 0], [100, 60]],
                            'speed': 1.2, 'stop_rate': 0.3}).route
    ts, d = sampled(route)
    vp = np.hypot(d[:, 1], d[:, 5])
    acc = (d[:, 1] * d[:, 2] + d[:, 5] * d[:, 6]) / vp
    assert (acc / vp >= -0.3 - 1e-9).all() and (np.diff(vp) <= 1e-12).all()
    end = d[-1]
    assert math.hypot(end[0] - 100.0, end[4] - 60.0) < 0.01
    assert route.arrival - route.length / 1.2 > 0.0  # the stop takes longer than cruising
    assert route.end - route.arrival == 10.0


def test_a_run_longer_than_the_route_is_refused_and_duration_auto_fits_it():
    route = {'kind': 'waypoints', 'points': [[0, 0], [100, 0], [100, 50]], 'speed': 1.0}
    s = scenario_from_dict({'base': 'paper', 'duration': 'auto', 'path': route})
    r = s.path.route
    assert r.end - 0.02 < s.duration <= r.end and r.arrival > 150.0
    with pytest.raises(ConfigError) as exc:
        scenario_from_dict({'base': 'paper', 'duration': 400, 'path': route})
    msg = str(exc.value)
    assert msg.startswith('duration: 400 s is longer than the route: its reference stops at '
                          'waypoint 3 at t = '), msg
    fix = float(msg.split('make duration at most ')[1].split(' s')[0])
    scenario_from_dict({'base': 'paper', 'duration': fix, 'path': route})
    with pytest.raises(ConfigError, match='^duration: auto needs a route'):
        scenario_from_dict({'base': 'paper', 'duration': 'auto'})


def test_a_stop_too_hard_for_the_models_sway_dynamics_names_stop_rate():
    with pytest.raises(ConfigError) as exc:
        scenario_from_dict({'base': 'paper', 'duration': 'auto', 'path': {
            'kind': 'waypoints', 'points': [[0, 0], [100, 0]], 'speed': 1.0, 'stop_rate': 0.5}})
    assert 'decelerates too hard' in str(exc.value)
    assert 'make path.stop_rate less than d22 / m22 = 0.4 1/s' in str(exc.value)


def offline_run(scenario):
    """Return the offline closed loop of a scenario as the analysis's Run."""
    tr = simulate(scenario)
    nan = np.full((len(tr.t), 8), np.nan)
    return Run(Path('offline'), scenario.to_dict(), tr.t, tr.state, tr.ref[:, 1:9], tr.cmd,
               nan, {})


@pytest.mark.parametrize('law,speed,offset', [('robust', 1.0, 1.0), ('paper', 0.5, 0.0)])
@pytest.mark.parametrize('degrees', [150.0, 170.0, 175.0, 180.0])
def test_sharp_turns_are_flown_within_the_tolerance_by_both_laws(degrees, law, speed, offset):
    """The offline engine: fly-over turns up to a U-turn, in the default 5 m tolerance.

    The robust law starts 1 m off the route; the paper's law, which drifts off straight legs
    (docs/missions.md, "Which law": from 1 m off it misses the last waypoint by 6-7 m), on it.
    """
    near = 0.05
    a = math.radians(degrees)
    points = [[0.0, 0.0], [70.0, 0.0], [70.0 + 50.0 * math.cos(a), 50.0 * math.sin(a)]]
    s = scenario_from_dict({
        'base': 'paper', 'duration': 'auto', 'controller': {'law': law},
        'path': {'kind': 'waypoints', 'points': points, 'speed': speed, 'turn_radius': 8.0,
                 'turn': 'fly_over'},
        'initial_state': {'x': 0.0, 'y': -offset, 'u': speed},
        'limits': {'tau_u_max': 150.0, 'tau_r_max': 40.0}})
    run = offline_run(s)
    m = mission_metrics(run, s.path.route)
    assert m['waypoints_reached'] == 3 and m['legs_completed'] == 2, m['waypoint_passes']
    turn, last = m['waypoint_passes'][1:]
    assert turn['closest_m'] < near, turn  # through the turn's waypoint
    assert last['closest_m'] < near, last
    assert turn['reached_t_s'] < last['reached_t_s'] < s.path.route.arrival, last
    assert abs(run.state[-1, 3]) < 0.01  # the ship at rest at the end


def test_a_ship_never_near_its_route_reaches_no_waypoint():
    """The harbour route with the ship started 50 m south of it, at rest, for 40 s."""
    base = load_scenario(str(ROOT / 'scenarios' / 'harbour_route.yaml'))
    s = base.with_(duration=40.0, initial_state=base.initial_state.__class__(
        x=0.0, y=-50.0, psi=0.0, u=0.0))
    run = offline_run(s)
    m = mission_metrics(run, s.path.route)
    assert m['waypoints_reached'] == 0 and m['legs_completed'] == 0
    assert m['last_waypoint_reached_t_s'] is None
    first = m['waypoint_passes'][0]
    assert 20.0 < first['closest_m'] <= 50.0 and 0.0 <= first['closest_t_s'] <= 40.0
    line = legs_line(m)
    assert line.startswith('route: 0 of 4 legs completed (none) by the ship: 0 of 5 waypoints '
                           'reached by the ship (within 5 m); missed: waypoint 1 (closest '), line
    assert 'the last waypoint not reached' in line


def test_waypoint_passes_are_reached_at_any_time_and_timed_in_order():
    t = np.arange(5.0)
    xy = np.array([[0, 9], [0, 4], [0, 1], [0, 3], [0, 8]], dtype=float)
    (p,) = waypoint_passes(t, xy, [(0.0, 0.0)], 5.0)
    assert p == {'waypoint': 1, 'closest_m': 1.0, 'closest_t_s': 2.0, 'reached': True,
                 'reached_t_s': 1.0}
    (q,) = waypoint_passes(t, xy, [(0.0, 0.0)], 0.5)
    assert not q['reached'] and q['reached_t_s'] is None and q['closest_m'] == 1.0
    # Out and back (a U-turn at (0, 10)): the last waypoint, (0, 2), passed on the way out
    # at t = 2, is reached on the way back, after the turn's waypoint.
    t = np.arange(11.0)
    xy = np.column_stack([np.zeros(11), [0, 1, 2, 4, 6, 8, 10, 8, 6, 4, 2.5]])
    a, b, c = waypoint_passes(t, xy, [(0.0, 0.0), (0.0, 10.0), (0.0, 2.0)], 1.0)
    assert (a['reached_t_s'], b['reached_t_s'], c['reached_t_s']) == (0.0, 6.0, 10.0)
    assert c['closest_m'] == 0.0 and c['closest_t_s'] == 2.0  # over the whole track
    # Out of order: the waypoint is still reached, at its first time.
    a, b = waypoint_passes(t, xy, [(0.0, 10.0), (0.0, 1.0)], 0.5)
    assert a['reached_t_s'] == 6.0 and b['reached'] and b['reached_t_s'] == 1.0
    (m,) = waypoint_passes(t, xy, [(5.0, 8.0)], 1.0)
    assert not m['reached'] and m['closest_t_s'] == 5.0 and m['closest_m'] == 5.0


def test_survey_coverage_of_a_clean_run_and_of_one_that_skips_a_line():
    s = scenario_from_dict({
        'base': 'paper', 'duration': 'auto',
        'path': {'kind': 'survey', 'area': [[0, 0], [80, 0], [80, 60], [0, 60]],
                 'spacing': 20.0, 'turn_radius': 5.0, 'speed': 1.0},
        'initial_state': {'x': -9.2, 'y': 9.0, 'psi': 0.0, 'u': 1.0}})
    run = offline_run(s)
    m = mission_metrics(run, s.path.route, path=s.path)
    assert m['coverage']['fraction'] >= 0.99, m['coverage']
    assert m['waypoints_reached'] == 6
    # Without the samples of line 2 (leg 3), a third of the area is left.
    legs = np.array([s.path.route.leg_at(t) for t in run.t])
    xy = run.state[legs != 2, :2]
    fraction, gaps, cell = survey_coverage(s.path.polygon, 20.0, xy)
    assert 1.0 - 1.0 / 3.0 - 0.03 < fraction < 1.0 - 1.0 / 3.0 + 0.01, fraction
    assert len(gaps) and (np.abs(gaps[:, 1] - 30.0) <= 10.0 + cell).all()  # line 2's swath


def test_coverage_counts_only_what_is_within_half_a_spacing():
    square = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    line = np.column_stack([np.linspace(-1, 11, 1201), np.full(1201, 5.0)])
    assert survey_coverage(square, 10.0, line)[0] == 1.0
    assert abs(survey_coverage(square, 4.0, line)[0] - 0.4) < 0.01  # y in [3, 7]
    assert survey_coverage(square, 4.0, np.empty((0, 2)))[0] == 0.0


def test_a_survey_with_fly_over_turns_needs_a_spacing_for_them():
    with pytest.raises(ConfigError) as exc:
        Survey(area=(0.0, 0.0, 200.0, 0.0, 200.0, 100.0, 0.0, 100.0), spacing=40.0,
               turn='fly_over')
    assert 'spacing: 40 m is less than the two 90 deg fly-over turns between lines need ' \
        '(44 m at turn_radius 10 m); make spacing at least 44.1 m' in str(exc.value)
    ok = Survey(area=(0.0, 0.0, 200.0, 0.0, 200.0, 100.0, 0.0, 100.0), spacing=50.0,
                turn='fly_over')
    assert ok.route.kinds[1] == 'fly_over' and max(ok.route.passing) == 0.0


def test_a_campaign_over_a_routes_speed_ends_each_run_with_its_own_route(tmp_path):
    """duration: auto of the base scenario file stays auto in every run of a campaign."""
    import yaml
    from ship_sil.campaign.spec import expand, load_spec
    spec = tmp_path / 'spec.yaml'
    spec.write_text(yaml.safe_dump({
        'name': 'speeds', 'scenario': str(ROOT / 'scenarios' / 'harbour_route.yaml'),
        'grid': {'path.speed': [0.8, 1.2]}, 'steady_after': 100}))
    slow, fast = expand(load_spec(spec), tmp_path)
    ends = [scenario_from_dict(run['scenario']).path.route.end for run in (slow, fast)]
    assert [run['scenario']['duration'] for run in (slow, fast)] == \
        [math.floor(end * 50 + 1e-9) / 50 for end in ends]
    assert slow['scenario']['duration'] > 900.0 > fast['scenario']['duration']
