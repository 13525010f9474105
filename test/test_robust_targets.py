"""The cheap pieces of ship_sil.analysis.targets (scripts/robust_targets.py) on tiny inputs."""

import json
import math

import numpy as np
import pytest
from ship_planner.paths import Circle, Line
from ship_sil.analysis import targets


def test_distance_to_polyline_against_hand_computed_distances():
    poly = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]
    points = [(5.0, 3.0),     # above the first segment: 3
              (12.0, 5.0),    # right of the second: 2
              (-3.0, 4.0),    # beyond the start: to (0, 0), 5
              (13.0, 14.0),   # beyond the end: to (10, 10), 5
              (7.0, 2.0),     # inside the corner: 2 from the first, 3 from the second
              (10.0, 0.0)]    # on the corner
    d = targets.distance_to_polyline(points, poly, block=4)  # several blocks
    assert np.allclose(d, [3.0, 2.0, 5.0, 5.0, 2.0, 0.0])
    assert np.allclose(targets.distance_to_polyline([(3.0, 4.0)], [(0.0, 0.0)]), [5.0])
    # a repeated vertex (a segment of zero length) changes nothing
    assert np.allclose(targets.distance_to_polyline(points, [poly[0], *poly]), d)


def test_geometric_distance_to_a_line_and_a_circle():
    line = Line(speed=1.0, heading=math.pi / 2, x0=1.0, y0=0.0)  # x = 1, towards +y
    assert np.allclose(targets.line_cross_track([(0.0, 5.0), (3.0, -2.0)], line), [1.0, -2.0])
    circle = Circle(radius=25.0, speed=1.0, center_x=1.0, center_y=2.0)
    d = targets.path_distance([(1.0, 2.0), (1.0 + 30.0, 2.0), (1.0, 2.0 - 24.0)], circle, 100.0)
    assert np.allclose(d, [25.0, 5.0, 1.0])


def test_decay_rate_of_an_exponential_and_of_an_oscillating_one():
    t = np.arange(0.0, 300.0, 0.02)
    rate, t0, t1 = targets.decay_rate(t, -0.5 * np.exp(-0.05 * t))
    assert rate == pytest.approx(0.05, rel=1e-9)
    assert t0 == pytest.approx(math.log(0.5 / 0.4) / 0.05, abs=0.02)
    assert t1 == pytest.approx(math.log(0.5 / 1e-4) / 0.05, abs=0.02)
    # zero crossings are not decay: the envelope's rate
    rate, _, _ = targets.decay_rate(t, 0.5 * np.exp(-0.03 * t) * np.cos(0.5 * t))
    assert rate == pytest.approx(0.03, rel=0.05)
    # no window (never below 0.4 m): no rate
    assert math.isnan(targets.decay_rate(t, np.ones_like(t))[0])


def test_a_short_capture_run_gives_finite_numbers():
    r = targets.capture_job({'path': 'circle', 'distance': 20.0, 'heading_deg': 90,
                             'duration': 20.0})
    assert r['status'] == 'ok', r
    assert r['deadline_s'] == 140.0
    for key in ('max_distance_m', 'final_path_distance_m', 'final_reference_distance_m'):
        assert math.isfinite(r[key]), (key, r)
    assert r['max_distance_m'] >= 20.0 - 1e-9  # it starts 20 m outside the circle
    assert len(r['track']) == 1000 // targets.TRACK_EVERY + 1
    assert r['track'][0] == pytest.approx([45.0, 0.0])


def test_capture_starts_right_of_the_route_and_outside_the_circle():
    data, deadline = targets.capture_scenario('route', 50.0, 45.0)
    assert data['initial_state']['y'] == pytest.approx(-50.0, abs=0.01)  # south of waypoint 1
    assert data['duration'] == 756.24 and deadline == 170.0  # the route's own (auto) duration
    assert data['controller']['law'] == 'robust'
    data, _ = targets.capture_scenario('circle', 200.0, 0.0)
    assert (data['initial_state']['x'], data['duration']) == (225.0, 380.0)


def test_the_limited_campaigns_are_the_unlimited_runs_with_limits():
    _, _, base = targets.campaign_runs(targets.UNLIMITED)
    for name, limits in (('robustness_robust_saturated', {'tau_u_max': 30.0, 'tau_r_max': 20.0}),
                         ('robustness_robust_yaw40', {'tau_r_max': 40.0}),
                         ('robustness_robust_surge100', {'tau_u_max': 100.0})):
        _, _, runs = targets.campaign_runs(name)
        assert len(runs) == len(base) == 100
        for a, b in zip(base, runs):
            assert a['overrides'] == b['overrides']
            sa, sb = dict(a['scenario']), dict(b['scenario'])
            assert sa.pop('name') != sb.pop('name')
            assert {**sa.pop('limits'), **limits} == sb.pop('limits')
            assert sa == sb  # seed included


def test_noise_free_zeroes_every_odometry_noise_and_json_is_standard():
    data = targets.noise_free({'odometry': {'position_sigma': 0.01, 'heading_sigma': 0.002,
                                            'velocity_sigma': 0.005, 'yaw_rate_sigma': 0.002,
                                            'dropout': 0.0}})
    assert set(data['odometry'].values()) == {0.0}
    text = json.dumps(targets._plain({'a': math.inf, 'b': [np.float64('nan'), np.int64(3)]}),
                      allow_nan=False)
    assert json.loads(text) == {'a': 'inf', 'b': ['nan', 3]}


def test_surge_deficit_of_a_need_beyond_the_limit_and_its_catch_up():
    """7 N beyond a 30 N limit for 10 s (d11 = 70): 1 m behind; then caught up at 0.1 m/s."""
    t = np.arange(0.0, 100.0, 0.02)
    need = np.where((t >= 20.0) & (t < 30.0), 37.0, 23.0)
    d = targets.surge_deficit(t, need, 70.0, 30.0, after=0.0, window=0.02)
    assert d == pytest.approx(1.0, abs=0.01)
    # a second episode 5 s later starts from what is left (0.5 m): 1.5 m at its end
    need2 = np.where((t >= 35.0) & (t < 45.0), 37.0, need)
    assert targets.surge_deficit(t, need2, 70.0, 30.0, 0.0, 0.02) == pytest.approx(1.5, abs=0.01)
    # a negative need counts by its magnitude (braking), and before after nothing counts
    assert targets.surge_deficit(t, -need, 70.0, 30.0, 0.0, 0.02) == pytest.approx(1.0, abs=0.01)
    assert targets.surge_deficit(t, need, 70.0, 30.0, after=30.0, window=0.02) == 0.0
    assert targets.surge_deficit(t, need, 70.0, 40.0, after=0.0) == 0.0


def test_wind_heading_need_on_a_line_in_a_beam_wind_and_in_calm_water():
    """The need is the heading that balances the sway; zero on the planner's own path."""
    from types import SimpleNamespace
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import scenario_from_dict
    p = SimpleNamespace(m11=200.0, m22=250.0, d22=100.0)
    speed, wind, c_y = 0.5, 6.0, 0.08
    t = np.arange(0.0, 20.0, 0.02)
    ref = np.zeros((len(t), 12))
    ref[:, 0], ref[:, 1], ref[:, 4] = t, speed * t, speed  # a line along +x at 0.5 m/s
    # on a line, m22 v' = 0 and r = 0: -d22 U sin(psi) = c_y A (U sin(psi) + S cos(psi)),
    # A = |relative wind| = sqrt(U^2 + S^2) whatever the heading
    a = math.hypot(speed, wind)
    expected = abs(math.atan(c_y * a * wind / (speed * (p.d22 + c_y * a))))
    need = targets.wind_heading_need(ref, p, (0.0, 0.0), (0.0, wind), c_y, after=0.0)
    assert need == pytest.approx(expected, abs=2e-3)
    assert targets.wind_heading_need(ref, p, (0.0, 0.0), (0.0, 0.0), c_y, 0.0) < 2e-3
    # a current across the line needs the crab that makes good the path: atan(V / U)
    assert targets.wind_heading_need(ref, p, (0.0, 0.2), (0.0, 0.0), c_y, 0.0) == \
        pytest.approx(math.atan(0.2 / speed), abs=2e-3)
    # the paper's reference in calm water balances its own sway (its sideslip ODE)
    scenario = scenario_from_dict({'base': 'paper', 'name': 'need'})
    traj = simulate(scenario, 3000)
    assert targets.wind_heading_need(traj.ref, scenario.plant_model, (0.0, 0.0), (0.0, 0.0),
                                     c_y, after=0.0) < 5e-3
