"""The vessel targets (scripts/vessel_targets.py): the scenarios they build, one run."""

import math

import numpy as np
import pytest
from ship_sil.analysis import vessel_targets
from ship_sil.scenario import scenario_from_dict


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
