"""The vessel targets (scripts/vessel_targets.py): the scenarios they build, one run."""

import math

import numpy as np
import pytest
from ship_core.config import ConfigError
from ship_sil.analysis import vessel_targets
from ship_sil.scenario import scenario_from_dict
from ship_sil.vessels import VESSEL_DIR


def test_vessel_targets_scale_the_route_and_start_on_the_paths():
    """The targets' paths are scaled to the vessel's speed.

    The harbour route at U is the file's route scaled by U / 1 m/s, to its stop (duration
    auto); the circle's radius makes a 0.1 rad/s course rate; the paper's ship holds the line.
    """
    path, duration = vessel_targets.route_path(1.5)
    base = scenario_from_dict({'base': 'paper', 'name': 'r', 'duration': duration,
                               'path': vessel_targets.route_path(1.0)[0]})
    scaled = scenario_from_dict({'base': 'paper', 'name': 's', 'duration': duration,
                                 'path': path, 'limits': {}})
    assert duration == 'auto' and path['turn_radius'] == pytest.approx(15.0)
    assert path['waypoint_tolerance'] == pytest.approx(7.5)
    from ship_sil.vessels import load_vessel
    model = load_vessel('cybership2').nominal_model()  # a small d22 / m22: a slow stop
    slow = vessel_targets.scenario('cybership2', 'route', 0.0)['path']
    assert slow['stop_rate'] == pytest.approx(0.5 * model.d22 / model.m22)
    assert slow['stop_rate'] < 0.2
    assert np.allclose(np.array(scaled.path.route.points), 1.5 * np.array(base.path.route.points))
    circle = vessel_targets.scenario('otter', 'circle', 0.0)
    assert circle['path']['radius'] == pytest.approx(15.0)
    assert (circle['initial_state']['x'], circle['initial_state']['psi']) == (15.0, math.pi / 2)
    row = vessel_targets.job({'vessel': 'paper', 'path': 'line', 'current': 0.1})
    assert row['status'] == 'ok' and row['reference_max_m'] < 0.01


def test_a_vessels_robust_gains_are_the_defaults_of_its_scenarios():
    """vessel: cybership2 brings its tuned gains; a scenario's own gain wins, key by key."""
    tuned = scenario_from_dict({'base': 'paper', 'vessel': 'cybership2'}).controller.robust
    assert (tuned.ki, tuned.integral_radius, tuned.current_gain) == (0.003, 2.0, 0.1)
    own = scenario_from_dict({'base': 'paper', 'vessel': 'cybership2',
                              'controller': {'robust': {'ki': 0.0}}}).controller.robust
    assert (own.ki, own.current_gain) == (0.0, 0.1)
    # the paper's vessel has none: its scenario is the paper's
    assert scenario_from_dict({'base': 'paper', 'vessel': 'paper'}).controller == \
        scenario_from_dict({'base': 'paper'}).controller


def test_a_bad_robust_gain_in_a_vessel_file_is_named_with_its_file(tmp_path):
    text = (VESSEL_DIR / 'cybership2.yaml').read_text()
    assert '  ki: 0.003\n' in text
    for bad, match in (('  kj: 0.003\n', r'robust_gains\.kj: unknown key; allowed keys here:'),
                       ('  ki: -1\n', r'robust_gains\.ki: must be >= 0'),
                       ('  ki: fast\n', r'robust_gains\.ki: expected a number')):
        boat = tmp_path / 'boat.yaml'
        boat.write_text(text.replace('  ki: 0.003\n', bad))
        with pytest.raises(ConfigError, match=rf'^vessel: {boat}: {match}'):
            scenario_from_dict({'base': 'paper', 'vessel': str(boat)})
    block = 'robust_gains:\n  current_gain: 0.1\n  ki: 0.003\n  integral_radius: 2.0\n'
    assert block in text
    boat.write_text(text.replace(block, 'robust_gains: [1, 2]\n'))
    with pytest.raises(ConfigError, match=rf'^vessel: {boat}: robust_gains: expected a mapping'):
        scenario_from_dict({'base': 'paper', 'vessel': str(boat)})


@pytest.mark.parametrize('ki,largest', [(None, 0.2), (0.0, math.inf)])
def test_cybership2_circles_on_its_tuned_gains(ki, largest):
    """The path-frame integral removes the standing radial offset of a badly fitted turn.

    CyberShip II on a 3 m circle at 0.3 m/s: its diagonal nominal model drops the sway force
    of the yaw rate (d23 = 7.25), so the crab reference's sideslip is short and the ship
    circles outside the path; with the vessel's k_i the offset goes, without it it stays.
    """
    data = vessel_targets.scenario('cybership2', 'circle', 0.0)
    if ki is not None:
        data['controller']['robust'] = {'ki': ki}
    sc, traj, failed = vessel_targets.run_offline(data)
    assert failed is None
    after = traj.t >= vessel_targets.AFTER
    err = float(traj.position_error[after].max())
    if ki is None:
        assert err < largest
    else:
        assert err > 0.5  # the offset the integral removes
