"""Campaigns: spec expansion, the local pool and a Dask cluster agree, resumption, failures."""

import json
import signal
import subprocess
import sys
import time

from conftest import ROOT
import pytest
from ship_sil.campaign.runs import run_one
from ship_sil.campaign.spec import expand, load_spec, SpecError
import yaml

SMALL = {
    'name': 'small',
    'scenario': {'base': 'paper', 'duration': 10},
    'grid': {'gains.k': [0.03, 0.06]},
    'random': {'n': 3, 'seed': 4, 'fields': {
        'disturbance.current.speed': {'uniform': [0.0, 0.1]},
        'mismatch.m11': {'uniform': [-20, 20]},
        'odometry.position_sigma': {'choice': [0.0, 0.01]}}},
    'steady_after': 5,
}


def _spec(tmp_path, data, name='spec.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def campaign(*args, timeout=600):
    return subprocess.run([sys.executable, 'scripts/campaign.py', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_a_spec_expands_to_seeded_validated_runs(tmp_path):
    path = _spec(tmp_path, SMALL)
    runs = expand(load_spec(path), tmp_path)
    assert len(runs) == 6 and [r['id'] for r in runs] == [f'{i:04d}' for i in range(6)]
    assert runs == expand(load_spec(path), tmp_path)  # the same spec, the same runs
    assert [r['scenario']['seed'] for r in runs] == list(range(6))
    assert [r['overrides']['gains.k'] for r in runs] == [0.03] * 3 + [0.06] * 3
    # Each grid point gets the same random draws; the draws stay inside their ranges.
    for a, b in zip(runs[:3], runs[3:]):
        assert a['overrides']['mismatch.m11'] == b['overrides']['mismatch.m11']
    assert all(0 <= r['scenario']['disturbance']['current']['speed'] <= 0.1 for r in runs)
    assert runs[0]['scenario']['gains']['k'] == 0.03 and runs[0]['scenario']['duration'] == 10


def test_a_campaign_draws_the_vessel_and_its_actuators(tmp_path):
    """A vessel in the grid brings its hull, model, limits, thrusters and tuned gains.

    The per-thruster fields take one number for every thruster, and astern_ratio sets each
    k_astern from its k_ahead; the base's own gains stay the run's.
    """
    from ship_sil.vessels import load_vessel
    spec = {'name': 'vessels', 'steady_after': 5,
            'scenario': {'base': 'paper', 'duration': 10, 'controller': {
                'law': 'robust', 'robust': {'guidance_gain': 0.04}}},
            'grid': {'vessel': ['paper', 'cybership2', 'otter']}}
    runs = expand(load_spec(_spec(tmp_path, spec)), tmp_path)
    paper, cs2, otter = (r['scenario'] for r in runs)
    from ship_sil.scenario import scenario_from_dict
    assert paper['model'] == scenario_from_dict({'base': 'paper'}).to_dict()['model']
    assert 'thrusters' not in paper and paper['controller']['robust']['ki'] == 0.0
    v = load_vessel('cybership2')
    assert cs2['vessel'] == 'cybership2' and cs2['hull']['d23'] == 7.25
    assert cs2['limits']['tau_u_max'] == 2.0 and cs2['model']['d22'] == pytest.approx(
        v.nominal_model().d22)
    assert cs2['controller']['robust']['ki'] == 0.003  # the vessel's tuned gain
    assert cs2['controller']['robust']['guidance_gain'] == 0.04  # the spec's own stays
    assert otter['thrusters']['k_ahead'] == [0.01108, 0.01108]
    spec = {**spec, 'scenario': {**spec['scenario'], 'vessel': 'otter'}, 'grid': {},
            'random': {'n': 3, 'seed': 2, 'fields': {
                'thrusters.time_constant': {'uniform': [0.05, 0.5]},
                'thrusters.deadband': {'uniform': [0.0, 10.0]},
                'thrusters.astern_ratio': {'uniform': [0.4, 0.8]}}}}
    for r in expand(load_spec(_spec(tmp_path, spec)), tmp_path):
        t, o = r['scenario']['thrusters'], r['overrides']
        assert t['time_constant'] == [o['thrusters.time_constant']] * 2
        assert t['deadband'] == [o['thrusters.deadband']] * 2
        assert t['k_astern'] == pytest.approx([o['thrusters.astern_ratio'] * 0.01108] * 2)


@pytest.mark.parametrize('change, expected', [
    ({'colour': 1}, 'colour: unknown key'),
    ({'grid': {'gains.kk': [1]}}, 'gains.kk: no such scenario field'),
    ({'grid': {'gains.k': [-1]}, 'random': None}, 'run 0 (gains.k=-1): gains.k: must be > 0'),
    ({'random': {'n': 2, 'fields': {'gains.k': {'gauss': [0, 1]}}}}, 'random.fields.gains.k'),
    ({'random': {'n': 0}}, 'random: expected'),
    ({'name': 'a b'}, 'name: use letters'),
    ({'grid': {'vessel': ['titanic']}, 'random': None},
     "vessel: 'titanic' is not a vessel of the library"),
    ({'grid': {'vessel': ['paper'], 'thrusters.deadband': [1.0]}, 'random': None},
     "thrusters.deadband: the scenario's vessel has no thrusters"),
    ({'grid': {'vessel': ['otter'], 'thrusters.astern_ratio': [0]}, 'random': None},
     'thrusters.astern_ratio: expected a number > 0'),
])
def test_bad_specs_are_one_line(tmp_path, change, expected):
    path = _spec(tmp_path, {**SMALL, **change})
    with pytest.raises(SpecError, match=expected.replace('(', r'\(').replace(')', r'\)')):
        expand(load_spec(path), tmp_path)
    proc = campaign(path, '--out', tmp_path / 'out')
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert expected in proc.stderr and not (tmp_path / 'out').exists()


def test_a_failed_run_is_recorded_with_its_reason(tmp_path):
    run_dir = tmp_path / 'camp' / 'runs' / '0000'
    run_dir.mkdir(parents=True)
    (run_dir / 'scenario.yaml').write_text('base: paper\ngains: {k: -1}\n')
    result = run_one({'id': '0000', 'dir': str(run_dir), 'steady_after': 5.0,
                      'bounds': {'position_m': 0.1, 'heading_rad': 0.05}, 'lost_m': 2.5,
                      'timeout': 120})
    assert result['status'] == 'failed' and 'exit 2' in result['reason']
    assert 'gains.k: must be > 0' in result['reason']
    assert json.loads((run_dir / 'result.json').read_text())['status'] == 'failed'


def _table(out):
    return (out / 'results.csv').read_text()


@pytest.fixture
def dask_cluster(tmp_path):
    """Start a Dask scheduler and a worker of two processes, as on a cluster; yield its address."""
    import socket
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    address = f'tcp://127.0.0.1:{port}'
    logs = open(tmp_path / 'dask.log', 'w')
    procs = [subprocess.Popen([sys.executable, 'scripts/dask_cluster.py', 'scheduler', '--host',
                               '127.0.0.1', '--port', str(port), '--no-dashboard'], cwd=ROOT,
                              stdout=logs, stderr=subprocess.STDOUT)]
    time.sleep(2.0)
    procs.append(subprocess.Popen([sys.executable, 'scripts/dask_cluster.py', 'worker', address,
                                   '--nworkers', '2', '--no-dashboard'], cwd=ROOT, stdout=logs,
                                  stderr=subprocess.STDOUT))
    yield address
    for p in reversed(procs):
        p.terminate()
        p.wait(60)


def test_local_pool_and_dask_give_the_same_table_and_an_interrupted_campaign_resumes(
        tmp_path, dask_cluster):
    path = _spec(tmp_path, SMALL)
    local = campaign(path, '--out', tmp_path / 'local', '--workers', '2')
    assert local.returncode == 0, local.stdout + local.stderr
    assert '6/6 runs finished' in local.stdout and 'ETA' in local.stdout
    # The Dask campaign also runs each SIL run in one process (--in-process): the table must
    # not depend on the engine nor on the process layout.
    dask = campaign(path, '--out', tmp_path / 'dask', '--cluster', dask_cluster,
                    '--in-process')
    assert dask.returncode == 0, dask.stdout + dask.stderr
    assert f'Dask cluster {dask_cluster}' in dask.stdout
    assert 'in one process' in (tmp_path / 'dask' / 'runs' / '0000' / 'run.log').read_text()
    table = _table(tmp_path / 'local')
    assert table == _table(tmp_path / 'dask')
    lines = table.strip().splitlines()
    assert len(lines) == 7 and all(',ok,' in ln for ln in lines[1:])
    for i in range(6):  # every bag kept where the table says
        assert (tmp_path / 'local' / 'runs' / f'{i:04d}' / 'bag' / 'metadata.yaml').exists()
    assert {p.name for p in (tmp_path / 'local' / 'figures').iterdir()} == {
        'disturbance.current.speed.png', 'gains.k.png', 'mismatch.m11.png',
        'odometry.position_sigma.png'}
    # Interrupt a third campaign once two runs are done, then resume it.
    out = tmp_path / 'resumed'
    proc = subprocess.Popen([sys.executable, 'scripts/campaign.py', str(path), '--out',
                             str(out), '--workers', '2'], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while len(list(out.glob('runs/*/result.json'))) < 2:
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and 'run the same command again to resume' in err, err
    done = {p.parent.name: p.stat().st_mtime_ns for p in out.glob('runs/*/result.json')}
    assert 2 <= len(done) < 6
    again = campaign(path, '--out', out, '--workers', '2')
    assert again.returncode == 0, again.stdout + again.stderr
    assert f'{len(done)} already finished, {6 - len(done)} to run' in again.stdout
    assert _table(out) == table
    # The runs finished before the interruption were not run again.
    assert {p: (out / 'runs' / p / 'result.json').stat().st_mtime_ns for p in done} == done
    # A finished campaign has nothing left to do; a different spec in the same place is refused.
    assert '6 already finished, 0 to run' in campaign(path, '--out', out).stdout
    other = _spec(tmp_path, {**SMALL, 'steady_after': 6}, 'other.yaml')
    refused = campaign(other, '--out', out)
    assert refused.returncode == 2 and 'holds a different campaign' in refused.stderr
