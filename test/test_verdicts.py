"""Verdicts that fit a crabbing ship, and routes judged by their cross- and along-track errors.

Offline (the cores of the SIL nodes, no ROS): a law that crabs (the robust law) is judged
against its own heading reference (controller/estimate's crab_yaw, the Trajectory's
heading_reference), the error against the planner's heading kept as planner_heading_*; the
paper law's metrics and verdicts are those of before; a route's position is judged by its
cross- and along-track errors. (The SIL's bags give the same heading_reference:
test/test_campaign_offline.py.)
"""

import json
import math

import numpy as np
import pytest
from ship_sil.campaign.runs import METRIC_COLUMNS, OPTIONAL_COLUMNS, run_one, verdict
from ship_sil.yaml_io import dump

BOUNDS = {'position_m': 0.1, 'heading_rad': 0.05}
SPEC = {'bounds': BOUNDS, 'lost_m': 2.5}
#: The paper's path in a steady 0.1 m/s current across it (towards +y), robust law.
CROSS_CURRENT = {'base': 'paper', 'duration': 150.0, 'controller': {'law': 'robust'},
                 'disturbance': {'current': {'speed': 0.1, 'direction': 1.5708}}}
#: A short route of two legs with a 90 deg turn, the robust law, in a 0.1 m/s cross current.
ROUTE = {'base': 'paper', 'duration': 100.0, 'controller': {'law': 'robust'},
         'path': {'kind': 'waypoints', 'frame': 'local', 'points': [[0, 0], [50, 0], [50, 50]],
                  'speed': 1.0, 'turn_radius': 10.0},
         'reference_initial': {'equilibrium': True},
         'initial_state': {'x': 0.0, 'y': -1.0, 'psi': 0.0, 'u': 1.0},
         'limits': {'tau_u_max': 150.0, 'tau_r_max': 40.0},
         'disturbance': {'current': {'speed': 0.1, 'direction': 1.5708}}}


def offline(tmp_path, scenario: dict, steady_after: float, name='run') -> dict:
    """Return the offline result of one campaign run of scenario (ship_sil.campaign.runs)."""
    d = tmp_path / name
    d.mkdir()
    (d / 'scenario.yaml').write_text(dump(scenario, sort_keys=False))
    result = run_one({'id': name, 'dir': str(d), 'steady_after': steady_after,
                      'bounds': BOUNDS, 'lost_m': 2.5, 'engine': 'offline'})
    assert result['status'] == 'ok', result['reason']
    assert json.loads((d / 'result.json').read_text())['metrics'] == result['metrics']
    return result


def run_of(scenario: dict):
    """Return (trajectory, Run) of the offline loop for a scenario mapping."""
    from ship_sil.analysis.offline import run_of_trajectory
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import scenario_from_dict
    s = scenario_from_dict(scenario)
    traj = simulate(s)
    return traj, run_of_trajectory(traj, s)


def test_a_crabbing_law_is_judged_against_its_own_heading_and_holds(tmp_path):
    # In a 0.1 m/s current across the path the robust law holds the path by crabbing: its
    # heading is far off the planner's, on its own reference; the run holds.
    result = offline(tmp_path, CROSS_CURRENT, 100.0)
    m = result['metrics']
    assert set(m) == {*METRIC_COLUMNS, 'planner_heading_rms_rad', 'planner_heading_max_rad'}
    assert m['position_max_m'] < BOUNDS['position_m']
    assert m['heading_max_rad'] < BOUNDS['heading_rad'] < 0.2 < m['planner_heading_max_rad']
    assert m['heading_rms_rad'] < m['planner_heading_rms_rad']
    assert verdict(result, SPEC) == 'holds'
    # The heading error is the true heading against the law's crab heading, sample by sample.
    from ship_sil.analysis.metrics import metrics
    from ship_sil.analysis.tracking import heading_errors
    traj, run = run_of(CROSS_CURRENT)
    assert run.crabs and np.array_equal(run.heading_reference, traj.heading_reference)
    assert not np.isnan(traj.heading_reference).any()  # every sample answered by the law
    # (The Run's heading is the true one through a quaternion, as a reader of Odometry sees it.)
    assert np.allclose(run.heading_error, heading_errors(traj.state[:, 2],
                                                         traj.heading_reference), atol=1e-12)
    assert np.allclose(run.planner_heading_error, traj.heading_error, atol=1e-12)
    full = metrics(run, transient=100.0)
    assert full['heading_reference'] == 'law'
    late = run.t >= 100.0
    assert full['after_transient']['heading_max_rad'] == m['heading_max_rad'] == \
        float(run.heading_error[late].max())
    assert full['after_transient']['planner_heading_max_rad'] == \
        m['planner_heading_max_rad'] == float(run.planner_heading_error[late].max())
    assert full['final']['planner_heading_rad'] == pytest.approx(traj.heading_error[-1],
                                                                 abs=1e-12)
    assert math.isinf(full['planner_heading_settling_s'])  # never within 0.05 rad of it


@pytest.mark.filterwarnings('ignore:overflow encountered:RuntimeWarning')
def test_the_heading_reference_is_held_where_the_law_did_not_run():
    # What the node publishes on controller/estimate: for a refused sample the crab heading
    # of the law's last command; NaN before its first; a dropped sample has no row.
    traj, run = run_of({'base': 'paper', 'duration': 4, 'controller': {'law': 'robust'},
                        'odometry': {'heading_sigma': 1.0e+308}})
    href = traj.heading_reference
    refused = np.flatnonzero(traj.refused)
    assert len(refused) > 5
    for k in refused:
        before = href[:k][~np.isnan(href[:k])]
        assert (np.isnan(href[k]) and not len(before)) or href[k] == before[-1], k
    assert np.array_equal(run.heading_reference, href[traj.answered], equal_nan=True)
    # Where the law has no heading reference yet, the ship is judged against the planner's.
    nan = np.isnan(run.heading_reference)
    assert np.array_equal(run.heading_error[nan], run.planner_heading_error[nan])
    # A dropped sample is no row, and the paper's law records no heading reference.
    traj, run = run_of({'base': 'paper', 'duration': 4, 'odometry': {'dropout': 0.1}})
    assert traj.heading_reference is None and run.heading_reference is None
    assert not run.crabs and np.array_equal(run.heading_error, run.planner_heading_error)


#: The paper law's campaign metrics of PAPER_RUN (steady_after 20 s), as the code before
#: the crab-aware verdicts gave them (git f67aa9e).
PAPER_RUN = {'base': 'paper', 'duration': 40.0,
             'disturbance': {'current': {'speed': 0.05, 'direction': 1.0},
                             'wind': {'speed': 5.0, 'direction': 2.0}},
             'odometry': {'position_sigma': 0.01, 'heading_sigma': 0.002, 'dropout': 0.05}}
PAPER_METRICS = {
    'final_heading_rad': 0.0018263542292102919,
    'final_position_m': 0.547664314228222,
    'heading_max_rad': 0.005244993046235935,
    'heading_rms_rad': 0.003878193718814324,
    'heading_settling_s': 1.1800000000000002,
    'position_max_first_third_m': 0.4555187835507105,
    'position_max_last_third_m': 0.547664314228222,
    'position_max_m': 0.547664314228222,
    'position_rms_m': 0.484941455791199,
    'position_settling_s': math.inf,
    'tau_r_rms_nm': 114.07081443671477,
    'tau_u_rms_n': 20.485250810405734,
    'time_in_saturation_s': 0.0,
}


def test_the_paper_laws_metrics_and_verdict_are_unchanged(tmp_path):
    result = offline(tmp_path, PAPER_RUN, 20.0)
    assert result['metrics'] == PAPER_METRICS  # the same keys, the same numbers
    assert verdict(result, SPEC) == 'degraded'
    from ship_sil.analysis.metrics import metrics
    _, run = run_of(PAPER_RUN)
    m = metrics(run, transient=20.0)
    assert m['heading_reference'] == 'planner' and 'planner_heading_settling_s' not in m
    assert not any(k.startswith('planner_') for k in {*m['after_transient'], *m['final']})


def test_a_route_is_judged_by_its_cross_and_along_track_errors(tmp_path):
    from ship_sil.analysis.mission import route_of, track_errors
    result = offline(tmp_path, ROUTE, 50.0)
    m = result['metrics']
    assert set(m) == {*METRIC_COLUMNS, *OPTIONAL_COLUMNS}
    # The largest errors in magnitude after steady_after, split along the path's tangent.
    _, run = run_of(ROUTE)
    _, along, cross = track_errors(run, route_of(run.scenario))
    late = run.t >= 50.0
    assert m['cross_track_max_m'] == float(np.abs(cross[late]).max())
    assert m['along_track_max_m'] == float(np.abs(along[late]).max())
    assert m['cross_track_rms_m'] == pytest.approx(math.sqrt(np.mean(cross[late] ** 2)))
    assert max(m['cross_track_max_m'], m['along_track_max_m']) <= m['position_max_m']
    # The verdict takes the larger of the two in place of the distance to the reference.
    track = max(m['cross_track_max_m'], m['along_track_max_m'])
    expected = 'holds' if track < 0.1 and m['heading_max_rad'] < 0.05 else \
        'lost' if track > 2.5 else 'degraded'
    assert verdict(result, SPEC) == expected
    assert track < 2.5 and m['position_max_last_third_m'] < 2.5  # neither lost nor unstable


@pytest.mark.parametrize('cross, along, expected', [
    (0.08, 0.08, 'holds'),  # 0.113 m from the reference, within the bound on each axis
    (0.12, 0.01, 'degraded'),  # beside the track
    (0.01, 0.12, 'degraded'),  # behind (or ahead of) the reference on the track
    (3.0, 0.5, 'lost'),
    (math.nan, 0.01, 'unstable'),
    (None, None, 'degraded'),  # not a route: the distance (0.113 m) is judged
])
def test_the_verdict_of_a_route_takes_the_larger_of_its_track_errors(cross, along, expected):
    m = {'position_max_m': math.hypot(0.08, 0.08), 'heading_max_rad': 0.01,
         'position_max_first_third_m': 0.1, 'position_max_last_third_m': 0.1}
    if cross is not None:
        m['position_max_m'] = max(m['position_max_m'], math.hypot(cross, along))
        m.update(cross_track_max_m=cross, along_track_max_m=along)
    assert verdict({'status': 'ok', 'metrics': m}, SPEC) == expected
    # The heading is judged as given: for a crabbing law its own (planner's not judged).
    m.update(heading_max_rad=0.06, planner_heading_max_rad=0.01)
    assert verdict({'status': 'ok', 'metrics': m}, SPEC) in ('degraded', 'lost', 'unstable')
    m.update(heading_max_rad=0.01, planner_heading_max_rad=2.0)
    assert verdict({'status': 'ok', 'metrics': m}, SPEC) == expected


def test_a_table_has_the_columns_of_crabbing_and_route_runs_only_when_it_has_such_runs(
        tmp_path):
    import csv
    from ship_sil.campaign.campaign import Campaign
    from ship_sil.campaign.spec import expand, load_spec
    import yaml
    spec_path = tmp_path / 'mixed.yaml'
    spec_path.write_text(yaml.safe_dump({
        'name': 'mixed', 'scenario': {'base': 'paper', 'duration': 6},
        'grid': {'controller.law': ['paper', 'robust']}, 'steady_after': 2}))
    spec = load_spec(spec_path)
    runs = expand(spec, tmp_path)
    c = Campaign(spec, runs, tmp_path / 'out', engine='offline')
    c.prepare(overwrite=False)
    header = None
    for n, r in enumerate(runs):
        task = c.task(r, None)
        run_one(task)
        c.table()
        with open(tmp_path / 'out' / 'results.csv') as f:
            rows = list(csv.DictReader(f))
        header = list(rows[0])
        if n == 0:  # the paper law alone: the columns as before
            assert header[header.index('position_settling_s'):] == [*METRIC_COLUMNS, 'bag']
    assert header[-3:] == ['planner_heading_rms_rad', 'planner_heading_max_rad', 'bag']
    paper, robust = rows
    assert paper['planner_heading_max_rad'] == '' and float(robust['planner_heading_max_rad'])
