"""The offline campaign engine gives the SIL's results: the same runs, metrics and table.

A handful of the same runs (current, wind, noise with dropouts, model mismatch, both laws)
through both engines of ship_sil.campaign.runs.run_one: every metric within 1e-6 (for the
robust law those against its own heading reference and against the planner's), and the Run
built from the offline trajectory equal to the one load_run reads from the SIL's bag (the
robust law's heading reference too, from controller/estimate). Refused odometry (zero thrust,
the run goes on; the robust law's estimate held) and runs the SIL ends (divergence, a
reference that cannot go on, a bad scenario) end the same way offline. Then campaign.py
--engine offline --verify on a tiny campaign, on the local pool and on a Dask cluster.
"""

import json
import math
import subprocess
import sys

from conftest import ROOT
import numpy as np
import pytest
from ship_sil.campaign.runs import METRIC_COLUMNS, OPTIONAL_COLUMNS, run_one
from ship_sil.campaign.spec import expand, load_spec
from ship_sil.yaml_io import dump
import yaml

pytestmark = pytest.mark.ros

SPEC = {
    'name': 'offline',
    'scenario': {
        'base': 'paper', 'duration': 40, 'gains': {'derivative': 'printed'},
        'disturbance': {'current': {'variation': {'sigma': 0.005, 'tau': 60.0}},
                        'wind': {'gust': {'sigma': 1.0, 'tau': 5.0}}},
        'odometry': {'velocity_sigma': 0.005, 'yaw_rate_sigma': 0.002, 'dropout': 0.05}},
    'grid': {'controller.law': ['paper', 'robust']},
    'random': {'n': 2, 'seed': 3, 'fields': {
        'disturbance.current.speed': {'uniform': [0.0, 0.1]},
        'disturbance.current.direction': {'uniform': [-3.14159, 3.14159]},
        'disturbance.wind.speed': {'uniform': [0.0, 10.0]},
        'odometry.position_sigma': {'uniform': [0.0, 0.02]},
        'odometry.heading_sigma': {'uniform': [0.0, 0.005]},
        'mismatch.m11': {'uniform': [-20, 20]},
        'mismatch.d22': {'uniform': [-20, 20]}}},
    'steady_after': 20,
}
BOUNDS = {'position_m': 0.1, 'heading_rad': 0.05}


def _task(run_dir, engine, steady_after=20.0):
    return {'id': run_dir.name, 'dir': str(run_dir), 'steady_after': steady_after,
            'bounds': BOUNDS, 'lost_m': 2.5, 'timeout': 300, 'in_process': True,
            'engine': engine}


def _both(tmp_path, name, scenario: dict, steady_after=20.0):
    """Run a scenario through both engines; return (sil result, offline result)."""
    results = []
    for engine in ('sil', 'offline'):
        d = tmp_path / engine / name
        d.mkdir(parents=True)
        (d / 'scenario.yaml').write_text(dump(scenario, sort_keys=False))
        results.append(run_one(_task(d, engine, steady_after)))
        assert json.loads((d / 'result.json').read_text())['status'] == results[-1]['status']
    return results


def _assert_same_metrics(sil, off, law='paper'):
    """Assert the same metrics; law: the planner's heading kept alongside for 'robust'."""
    assert sil['status'] == off['status'] == 'ok', (sil['reason'], off['reason'])
    planner = {'planner_heading_rms_rad', 'planner_heading_max_rad'}
    assert planner <= set(OPTIONAL_COLUMNS)
    assert off['engine'] == 'offline' and set(off['metrics']) == set(sil['metrics']) == \
        set(METRIC_COLUMNS) | (planner if law == 'robust' else set())
    for c in off['metrics']:
        a, b = sil['metrics'][c], off['metrics'][c]
        assert a == b or abs(a - b) <= 1e-6, (c, a, b)


def test_the_offline_engine_gives_the_sils_metrics_and_run(tmp_path):
    from ship_sil.analysis.metrics import load_run
    from ship_sil.analysis.offline import run_of_trajectory
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import scenario_from_dict
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump(SPEC))
    runs = expand(load_spec(path), tmp_path)
    assert [r['scenario']['controller']['law'] for r in runs] == ['paper'] * 2 + ['robust'] * 2
    for r in runs:
        law = r['scenario']['controller']['law']
        sil, off = _both(tmp_path, r['id'], r['scenario'])
        _assert_same_metrics(sil, off, law)
        # The Run built from the trajectory is the one load_run reads from the bag.
        scenario = scenario_from_dict(r['scenario'])
        traj = simulate(scenario)
        bag = load_run(tmp_path / 'sil' / r['id'] / 'bag')
        mine = run_of_trajectory(traj, scenario)
        assert 0 < (~traj.answered).sum() < 0.15 * len(traj.t)  # dropped samples: no row
        assert np.array_equal(mine.t, bag.t)
        for field in ('state', 'truth', 'ref', 'cmd', 'diag'):
            a, b = getattr(bag, field), getattr(mine, field)
            assert a.shape == b.shape, field
            assert np.array_equal(np.isnan(a), np.isnan(b)), field
            assert np.nanmax(np.abs(a - b)) <= 1e-6, field
        assert np.array_equal(mine.diag[:, 7], bag.diag[:, 7])  # saturated
        # The robust law's own heading reference (controller/estimate's crab_yaw), by which
        # its heading is judged; the paper law's run has none (no such topic).
        if law == 'robust':
            a, b = bag.heading_reference, mine.heading_reference
            assert a.shape == b.shape == mine.t.shape and not np.isnan(a).any()
            assert np.abs(a - b).max() <= 1e-6
            assert np.abs(bag.heading_error - mine.heading_error).max() <= 1e-6
            assert np.abs(bag.planner_heading_error - mine.planner_heading_error).max() <= 1e-6
        else:
            assert bag.heading_reference is None and mine.heading_reference is None


@pytest.mark.filterwarnings('ignore:overflow encountered:RuntimeWarning')
def test_refused_odometry_and_runs_the_sil_ends_end_the_same_way_offline(tmp_path):
    # A heading noise of 1e308 gives infinite (so NaN) headings in about 1 sample of 10: the
    # SIL's controller answers them with zero thrust (REFUSED_ODOMETRY) and the run goes on.
    sil, off = _both(tmp_path, 'refused', {'base': 'paper', 'duration': 6,
                                           'odometry': {'heading_sigma': 1.0e+308}}, 2.0)
    _assert_same_metrics(sil, off)
    # The robust law's node publishes its estimate for a refused sample too, held from its
    # last command: the heading reference the offline loop records.
    from ship_sil.analysis.metrics import load_run
    from ship_sil.analysis.offline import run_of_trajectory
    robust = {'base': 'paper', 'duration': 6, 'controller': {'law': 'robust'},
              'odometry': {'heading_sigma': 1.0e+308}}
    sil, off = _both(tmp_path, 'refused_robust', robust, 2.0)
    _assert_same_metrics(sil, off, 'robust')
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import scenario_from_dict
    traj = simulate(scenario_from_dict({'base': 'paper', 'duration': 6,
                                        'odometry': {'heading_sigma': 1.0e+308}}))
    assert 10 < traj.refused.sum() < 100 and (traj.commanded[traj.refused] == 0.0).all()
    assert np.isnan(traj.diag[traj.refused]).all()
    scenario = scenario_from_dict(robust)
    traj = simulate(scenario)
    mine = run_of_trajectory(traj, scenario)
    bag = load_run(tmp_path / 'sil' / 'refused_robust' / 'bag')
    assert traj.refused.any() and np.array_equal(mine.t, bag.t)
    a, b = bag.heading_reference, mine.heading_reference
    assert np.array_equal(np.isnan(a), np.isnan(b)) and np.nanmax(np.abs(a - b)) <= 1e-6
    # analyze_bag.py writes (and prints) the heading errors of both references for this bag.
    proc = subprocess.run([sys.executable, 'scripts/analyze_bag.py', str(tmp_path / 'sil' /
                           'refused_robust' / 'bag'), '--out', str(tmp_path / 'analysis'),
                           '--transient', '2'],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "against the law's own heading reference" in proc.stdout, proc.stdout
    m = json.loads((tmp_path / 'analysis' / 'metrics.json').read_text())
    assert m['heading_reference'] == 'law' and m['transient_s'] == 2.0
    for key, error in (('heading_max_rad', bag.heading_error),
                       ('planner_heading_max_rad', bag.planner_heading_error)):
        assert m['after_transient'][key] == pytest.approx(float(error[bag.t >= 2.0].max()),
                                                          abs=1e-12)
    # The SIL ends these runs (exit 1, or exit 2 for a refused scenario): failed offline too,
    # with the same one line as the cause.
    for name, scenario, cause in (
            ('diverges', {'base': 'paper', 'duration': 6,
                          'disturbance': {'force_x': 1.0e+300}},
             'the simulated ship diverged at t = 0.02 s: x = 9.98e+293 m is beyond 1e+07 m'),
            ('reference', {'base': 'paper', 'duration': 6,
                           'model': {'m11': 2.0, 'm22': 2.5, 'm33': 0.8}},
             'the reference became impossible at t = 0.02 s: r = 533 rad/s is beyond '
             '100 rad/s'),
            ('bad', {'base': 'paper', 'duration': 6, 'gains': {'k': -1}},
             'gains.k: must be > 0')):
        sil, off = _both(tmp_path, name, scenario, 2.0)
        assert sil['status'] == off['status'] == 'failed', (name, sil, off)
        # (The SIL's reason is run_sil's last line; the cause is in its logs.)
        d = tmp_path / 'sil' / name
        log = ''.join(f.read_text() for f in [d / 'run.log', *(d / 'logs').glob('*.log')])
        assert cause in log and cause in off['reason'], (name, off, log[-2000:])
        assert off['reason'].startswith('offline: ') and '\n' not in off['reason']


def campaign(*args, timeout=300):
    return subprocess.run([sys.executable, 'scripts/campaign.py', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_an_offline_campaign_verifies_against_the_sil_on_the_pool_and_on_dask(tmp_path):
    spec = {**SPEC, 'scenario': {**SPEC['scenario'], 'duration': 20}, 'steady_after': 10,
            'grid': {}, 'random': {**SPEC['random'], 'n': 3}}
    path = tmp_path / 'tiny.yaml'
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / 'local'
    proc = campaign(path, '--out', out, '--engine', 'offline', '--verify', '1', '--workers',
                    '1', '--in-process', '--no-figures')
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'offline (no ROS)' in proc.stdout and '3/3 runs finished' in proc.stdout
    assert 'verify: every metric agrees within 1e-06' in proc.stdout, proc.stdout
    rows = list(csv_rows(out))
    worst = max(rows, key=lambda r: float(r['position_max_m']))
    assert f'through the SIL ({worst["run"]};' in proc.stdout
    assert all(r['status'] == 'ok' and r['bag'] == '' for r in rows)
    report = json.loads((out / 'verify.json').read_text())
    assert report['runs'] == [worst['run']] and not report['status'] + report['missing']
    assert all(c['max_abs_diff'] <= 1e-6 for c in report['columns'].values())
    assert (out / 'runs' / worst['run'] / 'verify' / 'bag' / 'metadata.yaml').exists()
    # The same columns as a SIL campaign's table, and the same table on a Dask cluster.
    sil_header = ['run', 'status', 'verdict', 'reason', 'seed',
                  *sorted(spec['random']['fields']), *METRIC_COLUMNS, 'bag']
    table = (out / 'results.csv').read_text()
    assert table.splitlines()[0].split(',') == sil_header
    dask = campaign(path, '--out', tmp_path / 'dask', '--engine', 'offline', '--cluster',
                    'local', '--workers', '1', '--no-figures')
    assert dask.returncode == 0, dask.stdout + dask.stderr
    assert (tmp_path / 'dask' / 'results.csv').read_text() == table
    # A directory holds one engine's results; --verify needs the offline engine.
    proc = campaign(path, '--out', out, '--no-figures')
    assert proc.returncode == 2 and 'holds the results of --engine offline' in proc.stderr
    proc = campaign(path, '--out', tmp_path / 'x', '--verify', '2')
    assert proc.returncode == 2 and '--engine offline' in proc.stderr


def csv_rows(out):
    import csv
    with open(out / 'results.csv') as f:
        yield from csv.DictReader(f)


def test_difference_of_metrics_treats_equal_infinities_as_equal():
    from ship_sil.campaign.campaign import _difference
    assert _difference(math.inf, math.inf) == 0.0 and _difference(1.0, 1.5) == 0.5
    assert _difference(math.inf, 3.0) == math.inf and _difference(None, 1.0) == math.inf
