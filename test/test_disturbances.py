"""Environment and imperfection models: statistics, physics, actuators, and in the SIL."""

import math

import numpy as np
import pytest
from ship_core.limits import ActuatorLimits
from ship_core.model import ShipParams
from ship_plant.environment import (Environment, GaussMarkovProcess, OdometryNoise,
                                    OdometrySensor)
from ship_plant.mismatch import ModelMismatch
from ship_plant.plant import (Current, Disturbance, GaussMarkov, make_derivative, Plant, ShipState,
                              WaveDrift, Wind)
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import BUILTIN, scenario_from_dict
from sil_helpers import read_mcap, run_sil
import yaml

P = ShipParams()
H = 0.02
EVERYTHING = {
    'base': 'paper', 'name': 'everything', 'duration': 20, 'seed': 5,
    'disturbance': {
        'current': {'speed': 0.05, 'direction': 0.5, 'variation': {'sigma': 0.02, 'tau': 30}},
        'wind': {'speed': 6.0, 'direction': 2.0, 'gust': {'sigma': 1.5, 'tau': 5}},
        'wave_drift': {'force': 2.0, 'direction': -1.0, 'variation': {'sigma': 1.0, 'tau': 30}},
    },
    'limits': {'tau_u_max': 600, 'tau_r_max': 400, 'tau_u_rate_max': 2000,
               'tau_r_rate_max': 2000, 'delay': 0.04},
    'odometry': {'position_sigma': 0.01, 'heading_sigma': 0.002, 'velocity_sigma': 0.005,
                 'yaw_rate_sigma': 0.002, 'dropout': 0.02},
    'mismatch': {'m11': 10, 'd11': -15, 'm33': 20},
}


def _autocorrelation(x, lag):
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


@pytest.mark.parametrize('sigma, tau', [(0.02, 1.0), (1.5, 5.0)])
def test_gauss_markov_statistics_match_its_parameters(sigma, tau):
    x = GaussMarkovProcess(sigma, tau, H, np.random.default_rng(1)).sample(400_000)
    n_eff = len(x) * H / (2 * tau)  # independent samples of a first-order process
    assert x.std() == pytest.approx(sigma, rel=4 / math.sqrt(n_eff))
    assert abs(x.mean()) < 4 * sigma / math.sqrt(n_eff)
    lag = int(round(tau / H))
    assert _autocorrelation(x, lag) == pytest.approx(math.exp(-1.0), abs=0.05)
    assert _autocorrelation(x, 1) == pytest.approx(math.exp(-H / tau), abs=0.01)


def test_environment_streams_are_seeded_and_independent():
    d = Disturbance(current=Current(variation=GaussMarkov(0.02, 2.0)),
                    wind=Wind(speed=5.0, gust=GaussMarkov(1.0, 2.0)),
                    wave_drift=WaveDrift(force=3.0, variation=GaussMarkov(0.5, 2.0)))

    def path(dist, seed, n=100_000):
        env = Environment(dist, H, seed)
        return np.array([np.take(env.segment(), [1, 2, 5, 7]) for _ in range(n)])

    a = path(d, 7)
    np.testing.assert_array_equal(a, path(d, 7))
    assert not np.array_equal(a, path(d, 8))
    for col, sigma in enumerate((0.02, 0.02, 1.0, 0.5)):
        assert a[:, col].std() == pytest.approx(sigma, rel=0.1)
    assert abs(np.corrcoef(a[:, 0], a[:, 1])[0, 1]) < 0.1  # the two current components
    # Turning the gusts off leaves the other sample paths exactly as they were.
    calm = Disturbance(current=d.current, wave_drift=d.wave_drift)
    b = path(calm, 7)
    np.testing.assert_array_equal(b[:, [0, 1, 3]], a[:, [0, 1, 3]])
    assert not b[:, 2].any()


def _forces(dist, psi, u=0.0, v=0.0):
    """Return the body (X, Y, N) on a ship with no command, from its accelerations."""
    f = make_derivative(P, dist)
    _, _, _, a_u, a_v, a_r = f(0.0, (0.0, 0.0, psi, u, v, 0.0), 0.0, 0.0, None)
    return (a_u * P.m11 + P.d11 * u, a_v * P.m22 + P.d22 * v, a_r * P.m33)


def test_wind_and_wave_drift_loads():
    w = Wind(speed=8.0, direction=0.3)
    x, y, n = _forces(Disturbance(wind=w), psi=0.3)  # wind from astern
    assert x == pytest.approx(w.c_x * 64.0) and y == pytest.approx(0.0, abs=1e-12)
    x, y, n = _forces(Disturbance(wind=w), psi=0.3 - math.pi / 2)  # from port... to starboard
    assert x == pytest.approx(0.0, abs=1e-12) and y == pytest.approx(w.c_y * 64.0)
    _, _, n = _forces(Disturbance(wind=w), psi=0.3 - math.pi / 4)
    assert n == pytest.approx(w.c_n * 64.0)  # sin(2 g) = 1
    # The ship's own motion is part of the relative wind: heading into still air at 2 m/s.
    x, _, _ = _forces(Disturbance(wind=Wind()), psi=0.0, u=2.0)
    assert x == 0.0  # no wind configured: no load at all
    x, _, _ = _forces(Disturbance(wind=Wind(speed=1e-9)), psi=0.0, u=2.0)
    assert x == pytest.approx(-Wind().c_x * 4.0, rel=1e-6)
    drift = Disturbance(wave_drift=WaveDrift(force=3.0, direction=math.pi / 2))
    x, y, n = _forces(drift, psi=0.0)  # pushing north on a ship heading east: to port
    assert (x, y, n) == pytest.approx((0.0, 3.0, 0.0), abs=1e-12)


def test_gusts_average_to_the_expected_wind_force():
    # E[X] = c_x E[V^2] = c_x (V^2 + sigma^2) for a ship at rest heading downwind.
    w = Wind(speed=6.0, direction=0.0, gust=GaussMarkov(1.5, 1.0))
    d = Disturbance(wind=w)
    env = Environment(d, H, 3)
    f = make_derivative(P, d)
    xs = [f(seg[0], (0, 0, 0, 0, 0, 0), 0.0, 0.0, seg)[3] * P.m11
          for seg in (env.segment() for _ in range(200_000))]
    assert np.mean(xs) == pytest.approx(w.c_x * (36.0 + 1.5 ** 2), rel=0.03)


def test_odometry_noise_and_dropouts_have_the_configured_statistics():
    noise = OdometryNoise(position_sigma=0.05, heading_sigma=0.01, velocity_sigma=0.02,
                          yaw_rate_sigma=0.003, dropout=0.1)
    truth = (10.0, -4.0, 1.0, 0.5, 0.05, 0.01)
    sensor = OdometrySensor(noise, 11)
    got = [sensor.measure(truth) for _ in range(100_000)]
    kept = np.array([g for g in got if g is not None]) - truth
    assert 1 - len(kept) / len(got) == pytest.approx(0.1, abs=0.005)
    np.testing.assert_allclose(kept.std(axis=0), [0.05, 0.05, 0.01, 0.02, 0.02, 0.003],
                               rtol=0.02)
    assert np.abs(kept.mean(axis=0)).max() < 1e-3
    again = OdometrySensor(noise, 11)
    assert [again.measure(truth) for _ in range(1000)] == got[:1000]
    assert OdometrySensor(OdometryNoise(), 11).measure(truth) == truth


def test_actuator_delay_rate_limit_and_clipping():
    lim = ActuatorLimits(tau_u_max=100.0, tau_r_rate_max=10.0, delay=3 * H)
    plant = Plant(P, ShipState(), H, limits=lim)
    applied = [plant.step(150.0 if k >= 0 else 0.0, 5.0)[:2] for k in range(10)]
    assert applied[:3] == [(0.0, 0.0)] * 3  # three periods of delay
    assert applied[3][0] == 100.0  # clipped
    rates = np.diff([a[1] for a in applied]) / H
    assert rates.max() <= 10.0 + 1e-9 and applied[3][1] == pytest.approx(10.0 * H)
    with pytest.raises(ValueError, match='whole number of periods'):
        Plant(P, ShipState(), H, limits=ActuatorLimits(delay=0.03))


def test_model_mismatch_scales_the_plant_only():
    s = scenario_from_dict({'base': 'paper', 'mismatch': {'m11': 20, 'd33': -20}})
    assert s.plant_model.m11 == pytest.approx(240.0) and s.plant_model.d33 == pytest.approx(40.0)
    assert s.model == BUILTIN['paper'].model and s.plant_model.m22 == s.model.m22
    assert ModelMismatch().apply(P) == P


def test_everything_is_recorded_and_the_same_seed_gives_the_same_bag(tmp_path):
    same = tmp_path / 'everything.yaml'
    same.write_text(yaml.safe_dump(EVERYTHING))
    other = tmp_path / 'other_seed.yaml'
    other.write_text(yaml.safe_dump(dict(EVERYTHING, seed=6)))
    for name, path in (('a', same), ('b', same), ('c', other)):
        run_sil('--scenario', path, '--out', tmp_path / name)
    a, b = read_mcap(tmp_path / 'a'), read_mcap(tmp_path / 'b')
    assert set(a) == set(b) and '/ship/odom/ground_truth' in a
    for topic in a:
        assert [m[2] for m in a[topic]] == [m[2] for m in b[topic]], topic
    c = read_mcap(tmp_path / 'c')
    assert [m[2] for m in c['/ship/odom']] != [m[2] for m in a['/ship/odom']]
    # The bag's scenario holds every model and the seed.
    info = yaml.safe_load((tmp_path / 'a' / 'metadata.yaml').read_text())
    stored = yaml.safe_load(info['rosbag2_bagfile_information']['custom_data']['scenario'])
    assert stored['seed'] == 5 and stored['disturbance']['wind']['gust']['sigma'] == 1.5
    assert stored['odometry']['dropout'] == 0.02 and stored['mismatch']['m33'] == 20
    # Lost odometry samples are missing from odom (and get no command), not from the truth.
    steps = 20 * 50
    assert len(a['/ship/odom/ground_truth']) == steps
    assert 0 < steps - len(a['/ship/odom']) < 0.05 * steps
    assert len(a['/ship/cmd_wrench']) == len(a['/ship/odom'])
    # And the SIL is the offline closed loop, noise, dropouts, delay and all.
    offline = simulate(scenario_from_dict(EVERYTHING))
    truth = np.array([[m.pose.pose.position.x, m.pose.pose.position.y]
                      for _, m, _ in a['/ship/odom/ground_truth']])
    assert np.abs(truth - offline.state[:, :2]).max() <= 1e-6
    kept = ~np.isnan(offline.measured[:, 0])
    odom = np.array([[m.pose.pose.position.x, m.twist.twist.linear.x]
                     for _, m, _ in a['/ship/odom']])
    assert np.abs(odom - offline.measured[kept][:, [0, 3]]).max() <= 1e-6


def test_a_steady_current_gives_the_standing_error_the_offline_loop_predicts(tmp_path):
    current = {'base': 'paper', 'name': 'current', 'duration': 60,
               'disturbance': {'current': {'speed': 0.05, 'direction': 0.0}}}
    path = tmp_path / 'current.yaml'
    path.write_text(yaml.safe_dump(current))
    run_sil('--scenario', path, '--out', tmp_path / 'bag')
    from ship_sil.analysis.metrics import load_run
    run = load_run(tmp_path / 'bag')
    offline = simulate(scenario_from_dict(current))
    calm = simulate(BUILTIN['paper'].with_(duration=60.0))
    np.testing.assert_allclose(run.position_error, offline.position_error, atol=1e-6)
    # The current leaves an error the calm water does not (the law has no integral action).
    late = offline.t >= 40.0
    assert offline.position_error[late].mean() > calm.position_error[late].mean() + 0.3
