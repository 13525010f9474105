"""Campaigns: many full SIL runs over a grid or seeded random draws of scenario fields.

``python scripts/campaign.py SPEC`` (see :func:`main`). A spec is YAML::

    name: robustness               # campaign name (letters, digits, - and _)
    scenario: paper                # built-in, YAML file, or a mapping (may use base:)
    grid:                          # optional: every combination of these values
      gains.k: [0.015, 0.03, 0.06]
    random:                        # optional: n seeded draws (per grid point)
      n: 100
      seed: 1
      fields:
        disturbance.current.speed: {uniform: [0.0, 0.1]}
        mismatch.m11: {uniform: [-20, 20]}
        gains.derivative: {choice: [exact, printed]}
    steady_after: 100              # start of the window the verdict judges [s]
    bounds: {position_m: 0.1, heading_rad: 0.05}
    lost_m: 2.5                    # a bounded error beyond this: the path is lost [m]

Run i gets the base scenario with its overrides and ``seed = scenario seed + i`` (every random
process of the run), is written to ``runs/<id>/scenario.yaml`` and run as its own
``run_sil.py`` process, which takes a ROS domain of its own; its bag stays in
``runs/<id>/bag``. The worker computes the run's metrics from the bag
(ship_sil.analysis.metrics) and writes ``runs/<id>/result.json`` atomically; a run that fails is recorded as failed with the
reason and the campaign goes on. ``results.csv`` (one row per run, ordered by id, no wall
times, so the same campaign gives the same table on any engine), ``summary.json`` and the
figures are rebuilt from the result files. Re-running the same command resumes: runs with a
result are not run again.

Engines: a local process pool (default, ``--workers``), or a Dask cluster (``--cluster
tcp://scheduler:8786``, or ``--cluster local`` for a Dask cluster on this machine). Dask was
chosen over Ray: pure-Python wheels (no raylet or object store daemons, 3 MB instead of
70 MB), a scheduler and workers started with two commands, and plain futures for tasks that
are themselves processes. On a cluster, the campaign directory and the project must be on a
shared filesystem at the same path on every worker.
"""

import argparse
import csv
import itertools
import json
import math
import os
from pathlib import Path
import random
import shutil
import signal
import subprocess
import sys
import time

from ship_core.config import ConfigError
import yaml

ROOT = Path(__file__).resolve().parents[3]
DISTRIBUTIONS = ('uniform', 'loguniform', 'normal', 'choice')
METRIC_COLUMNS = (
    'position_settling_s', 'heading_settling_s', 'position_rms_m', 'position_max_m',
    'heading_rms_rad', 'heading_max_rad', 'final_position_m', 'final_heading_rad',
    'tau_u_rms_n', 'tau_r_rms_nm', 'time_in_saturation_s', 'position_max_first_third_m',
    'position_max_last_third_m')
VERDICTS = ('holds', 'degraded', 'lost', 'unstable', 'failed')
STOP_FILE = '.interrupted'  # in the campaign directory while an interrupted campaign stops


class SpecError(ConfigError):
    """A bad campaign spec or option; the message names the key and the fix."""


# ---- The spec ----------------------------------------------------------------------------

def _set(data: dict, dotted: str, value) -> None:
    from ship_sil.scenario import set_field
    try:
        set_field(data, dotted, value)
    except ConfigError as exc:
        raise SpecError(str(exc)) from None


def _draw(rng: random.Random, field: str, dist):
    if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
        raise SpecError(f'random.fields.{field}: expected one of {{uniform: [lo, hi]}}, '
                        f'{{loguniform: [lo, hi]}}, {{normal: [mean, sd]}}, {{choice: [...]}}')
    kind, args = next(iter(dist.items()))
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise SpecError(f'random.fields.{field}.choice: expected a non-empty list')
        return args[rng.randrange(len(args))]
    if not (isinstance(args, list) and len(args) == 2
            and all(isinstance(a, (int, float)) for a in args)):
        raise SpecError(f'random.fields.{field}.{kind}: expected two numbers')
    a, b = float(args[0]), float(args[1])
    if kind == 'uniform':
        return a + (b - a) * rng.random()
    if kind == 'loguniform':
        if not 0 < a < b:
            raise SpecError(f'random.fields.{field}.loguniform: needs 0 < lo < hi')
        return math.exp(math.log(a) + (math.log(b) - math.log(a)) * rng.random())
    return rng.gauss(a, b)


def load_spec(path: Path) -> dict:
    """Read and check a campaign spec; return it with defaults filled in."""
    try:
        spec = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise SpecError(f'{path}: cannot read the campaign spec ({exc.strerror})') from None
    except yaml.YAMLError:
        raise SpecError(f'{path}: not valid YAML') from None
    if not isinstance(spec, dict):
        raise SpecError(f'{path}: expected a mapping with name, scenario, grid and/or random')
    known = {'name', 'scenario', 'grid', 'random', 'steady_after', 'bounds', 'lost_m'}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise SpecError(f'{path}: {unknown[0]}: unknown key; allowed: {", ".join(sorted(known))}')
    spec.setdefault('name', Path(path).stem)
    spec.setdefault('scenario', 'paper')
    spec.setdefault('grid', {})
    spec.setdefault('random', None)
    spec.setdefault('steady_after', 100.0)
    spec.setdefault('bounds', {})
    spec['bounds'] = {'position_m': 0.1, 'heading_rad': 0.05, **spec['bounds']}
    spec.setdefault('lost_m', 2.5)
    name = str(spec['name'])
    if not name or not all(c.isalnum() or c in '-_' for c in name):
        raise SpecError(f'name: use letters, digits, "-" and "_" only, got {name!r}')
    if not isinstance(spec['grid'], dict) or not all(
            isinstance(v, list) and v for v in spec['grid'].values()):
        raise SpecError('grid: expected a mapping of scenario fields to non-empty lists')
    r = spec['random']
    if r is not None and (not isinstance(r, dict) or not isinstance(r.get('n'), int)
                          or r['n'] < 1 or not isinstance(r.get('fields', {}), dict)):
        raise SpecError('random: expected {n: <int >= 1>, seed: <int>, fields: {...}}')
    return spec


def base_scenario(spec: dict, spec_dir: Path) -> dict:
    """Return the spec's base scenario as plain data."""
    from ship_sil.scenario import load_scenario, scenario_from_dict
    s = spec['scenario']
    if isinstance(s, dict):
        return scenario_from_dict(s, 'scenario.').to_dict()
    if s not in ('paper', 'paper_drag', 'paper_short') and not Path(s).is_absolute():
        s = str(spec_dir / s)
    return load_scenario(s).to_dict()


def expand(spec: dict, spec_dir: Path) -> list:
    """Return the runs of a spec: [{'id', 'overrides', 'scenario' (plain data)}].

    Every run's scenario is validated here, so a bad value stops the campaign before any run.
    """
    from ship_sil.scenario import scenario_from_dict
    base = base_scenario(spec, spec_dir)
    grid_fields = list(spec['grid'])
    points = [dict(zip(grid_fields, values))
              for values in itertools.product(*spec['grid'].values())] or [{}]
    r = spec['random']
    draws = [{}]
    if r is not None:
        rng = random.Random(r.get('seed', 0))
        fields = r.get('fields', {})
        draws = [{f: _draw(rng, f, d) for f, d in fields.items()} for _ in range(r['n'])]
    runs = []
    for point in points:
        for draw in draws:
            i = len(runs)
            overrides = {**point, **draw}
            data = json.loads(json.dumps(base))
            for field, value in overrides.items():
                _set(data, field, value)
            data['seed'] = int(base.get('seed', 0)) + i
            data['name'] = f'{spec["name"]}_{i:04d}'
            try:
                scenario = scenario_from_dict(data)
            except ConfigError as exc:
                raise SpecError(f'run {i} ({_describe(overrides)}): {exc}') from None
            runs.append({'id': f'{i:04d}', 'overrides': overrides,
                         'scenario': scenario.to_dict()})
    return runs


def _describe(overrides: dict) -> str:
    return ', '.join(f'{k}={v:.4g}' if isinstance(v, float) else f'{k}={v}'
                     for k, v in overrides.items()) or 'base scenario'


# ---- One run (executed by a worker: local process or Dask) ---------------------------------

def run_one(task: dict) -> dict:
    """Run one SIL run and write its result.json; return the result.

    task: {'id', 'dir' (the run's directory), 'steady_after', 'bounds', 'lost_m',
    'timeout'}; runs/<id>/scenario.yaml must exist. Never raises for a failed run.
    """
    run_dir = Path(task['dir'])
    bag = run_dir / 'bag'
    t0 = time.monotonic()
    if (run_dir.parent.parent / STOP_FILE).exists():  # the campaign was interrupted
        return {'id': task['id'], 'status': 'interrupted', 'reason': 'not started',
                'metrics': {}, 'wall_s': 0.0}
    cmd = [sys.executable, str(ROOT / 'scripts' / 'run_sil.py'), '--scenario',
           str(run_dir / 'scenario.yaml'), '--out', str(bag), '--overwrite', '--log-dir',
           str(run_dir / 'logs')] + ['--in-process'] * bool(task.get('in_process'))
    result = {'id': task['id'], 'status': 'failed', 'reason': '', 'metrics': {}}
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}  # a domain per run
    try:
        with open(run_dir / 'run.log', 'w') as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    cwd=ROOT, start_new_session=True)
            (run_dir / 'pid').write_text(str(proc.pid))
            if (run_dir.parent.parent / STOP_FILE).exists():  # interrupted while starting
                proc.terminate()
            try:
                rc = proc.wait(timeout=task.get('timeout'))
            except subprocess.TimeoutExpired:
                proc.terminate()  # run_sil stops its nodes and finalises the bag
                proc.wait(60)
                rc = None
        if rc == 0:
            result.update(status='ok', metrics=_metrics(bag, task))
        elif rc in (130, 143, -2, -15):
            result.update(status='interrupted', reason=f'run_sil exited with {rc}')
        else:
            lines = (run_dir / 'run.log').read_text(errors='replace').strip().splitlines()
            why = next((ln for ln in reversed(lines) if ln.startswith('run_sil: ')),
                       lines[-1] if lines else 'no output')
            result['reason'] = (f'timed out after {task["timeout"]:g} s' if rc is None
                                else f'exit {rc}: {why}')[:300]
    except Exception as exc:  # noqa: B902 - a campaign records every failure and goes on
        result['reason'] = f'{type(exc).__name__}: {exc}'[:300]
    finally:
        (run_dir / 'pid').unlink(missing_ok=True)
    result['wall_s'] = round(time.monotonic() - t0, 3)
    if result['status'] != 'interrupted':
        tmp = run_dir / 'result.json.tmp'
        tmp.write_text(json.dumps(result, indent=1, sort_keys=True) + '\n')
        tmp.replace(run_dir / 'result.json')
    return result


def _metrics(bag: Path, task: dict) -> dict:
    import numpy as np
    from ship_sil.analysis.metrics import load_run, metrics
    run = load_run(bag)
    m = metrics(run, task['bounds']['position_m'], task['bounds']['heading_rad'],
                transient=task['steady_after'])
    a, fin, ce = m['after_transient'], m['final'], m['control_effort']
    err = run.position_error[run.t >= task['steady_after']]
    third = max(1, len(err) // 3)
    first, last = float(np.max(err[:third])), float(np.max(err[-third:]))
    return {'position_settling_s': m['position_settling_s'],
            'heading_settling_s': m['heading_settling_s'],
            'position_rms_m': a['position_rms_m'], 'position_max_m': a['position_max_m'],
            'heading_rms_rad': a['heading_rms_rad'], 'heading_max_rad': a['heading_max_rad'],
            'final_position_m': fin['position_m'], 'final_heading_rad': fin['heading_rad'],
            'tau_u_rms_n': ce['tau_u_rms_n'], 'tau_r_rms_nm': ce['tau_r_rms_nm'],
            'time_in_saturation_s': ce['time_in_saturation_s'],
            'position_max_first_third_m': first, 'position_max_last_third_m': last}


def verdict(result: dict, spec: dict) -> str:
    """Return holds / degraded / lost / unstable / failed for a run's result.

    In the window after steady_after: holds: position and heading errors stay within the
    bounds; unstable: the error grows beyond lost_m (its largest value in the last third of
    the window exceeds lost_m and twice its largest value in the first third), or is not
    finite; lost: the error does not grow but exceeds lost_m (by default 2.5 m, the paper's
    initial offset: the loop holds the ship farther from the path than where it started);
    degraded: below lost_m, but not within the bounds. (Growth alone is no verdict: under
    gusts a small error can double between the thirds of a window and still be small.)
    """
    if result['status'] != 'ok':
        return 'failed'
    m = result['metrics']
    pos, head = m['position_max_m'], m['heading_max_rad']
    first, last = m['position_max_first_third_m'], m['position_max_last_third_m']
    if not all(math.isfinite(v) for v in (pos, head, first, last)) or \
            (last > spec['lost_m'] and last > 2.0 * first):
        return 'unstable'
    if pos < spec['bounds']['position_m'] and head < spec['bounds']['heading_rad']:
        return 'holds'
    return 'lost' if pos > spec['lost_m'] else 'degraded'


# ---- The campaign ----------------------------------------------------------------------------

class Campaign:
    """A campaign directory: its runs, their results, the table and the figures."""

    def __init__(self, spec: dict, runs: list, out: Path):
        self.spec, self.runs, self.out = spec, runs, Path(out)

    def prepare(self, overwrite: bool) -> None:
        """Create (or check, to resume) the directory and every run's scenario file."""
        index = {'name': self.spec['name'], 'spec': self.spec,
                 'runs': [{'id': r['id'], 'overrides': r['overrides']} for r in self.runs]}
        meta = self.out / 'campaign.json'
        if meta.exists() and not overwrite:
            old = json.loads(meta.read_text())
            if old.get('runs') != json.loads(json.dumps(index['runs'])) or \
                    old.get('spec') != json.loads(json.dumps(self.spec)):
                raise SpecError(f'--out: {self.out} holds a different campaign; choose another '
                                f'--out or add --overwrite')
        elif self.out.exists() and any(self.out.iterdir()) and not overwrite:
            raise SpecError(f'--out: {self.out} exists and is not a campaign; choose another')
        elif overwrite and self.out.exists():
            shutil.rmtree(self.out)
        try:
            (self.out / 'runs').mkdir(parents=True, exist_ok=True)
            meta.write_text(json.dumps(index, indent=1, sort_keys=True) + '\n')
            for r in self.runs:
                d = self.out / 'runs' / r['id']
                d.mkdir(exist_ok=True)
                (d / 'scenario.yaml').write_text(yaml.safe_dump(r['scenario'], sort_keys=False))
        except OSError as exc:
            raise SpecError(f'--out: cannot write {self.out} ({exc.strerror})') from None

    def result(self, run_id: str):
        """Return the stored result of a run, or None."""
        path = self.out / 'runs' / run_id / 'result.json'
        return json.loads(path.read_text()) if path.exists() else None

    def pending(self, retry_failed: bool) -> list:
        """Return the runs still to do (no result; or failed, with retry_failed)."""
        out = []
        for r in self.runs:
            res = self.result(r['id'])
            if res is None or (retry_failed and res['status'] != 'ok'):
                out.append(r)
        return out

    def task(self, run: dict, timeout: float, in_process: bool = False) -> dict:
        """Return the worker's task of a run (in_process: run_sil.py --in-process)."""
        return {'id': run['id'], 'dir': str((self.out / 'runs' / run['id']).resolve()),
                'steady_after': float(self.spec['steady_after']),
                'bounds': self.spec['bounds'], 'lost_m': float(self.spec['lost_m']),
                'timeout': timeout, 'in_process': in_process}

    def table(self) -> list:
        """Write results.csv and summary.json from the result files; return the rows."""
        fields = sorted({f for r in self.runs for f in r['overrides']})
        rows = []
        for r in self.runs:
            res = self.result(r['id'])
            if res is None:
                continue
            row = {'run': r['id'], 'status': res['status'], 'verdict': verdict(res, self.spec),
                   'reason': res['reason'], 'seed': r['scenario']['seed']}
            row.update({f: r['overrides'].get(f, '') for f in fields})
            row.update({c: res['metrics'].get(c, '') for c in METRIC_COLUMNS})
            row['bag'] = f'runs/{r["id"]}/bag' if res['status'] == 'ok' else ''
            rows.append(row)
        columns = ['run', 'status', 'verdict', 'reason', 'seed', *fields, *METRIC_COLUMNS,
                   'bag']
        tmp = self.out / 'results.csv.tmp'
        with open(tmp, 'w', newline='') as f:
            w = csv.DictWriter(f, columns)
            w.writeheader()
            for row in rows:
                w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        tmp.replace(self.out / 'results.csv')
        counts = {v: sum(1 for row in rows if row['verdict'] == v) for v in VERDICTS}
        summary = {'name': self.spec['name'], 'runs': len(self.runs), 'finished': len(rows),
                   'verdicts': counts, 'bounds': self.spec['bounds'],
                   'steady_after_s': self.spec['steady_after']}
        (self.out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n')
        return rows


# ---- Engines ------------------------------------------------------------------------------

class Progress:
    """A progress line: done/total, failures, elapsed time and ETA."""

    def __init__(self, total: int, done: int):
        self.total, self.done, self.failed = total, done, 0
        self.start, self.session = time.monotonic(), 0
        self.tty = sys.stdout.isatty()

    def update(self, result: dict) -> None:
        """Count one finished run and print the line."""
        self.done += 1
        self.session += 1
        self.failed += result['status'] != 'ok'
        elapsed = time.monotonic() - self.start
        eta = elapsed / self.session * (self.total - self.done)
        frac = self.done / self.total
        bar = '#' * int(30 * frac) + '.' * (30 - int(30 * frac))
        line = (f'[{bar}] {self.done}/{self.total} runs, {self.failed} failed, '
                f'elapsed {_hms(elapsed)}, ETA {_hms(eta)}  (run {result["id"]}: '
                f'{result["status"]}{", " + result["reason"] if result["reason"] else ""})')
        print(('\r' if self.tty else '') + line[:160], end='' if self.tty else '\n',
              flush=True)


def _hms(s: float) -> str:
    s = int(round(s))
    return f'{s // 3600}h{s // 60 % 60:02d}m{s % 60:02d}s' if s >= 3600 else \
        f'{s // 60}m{s % 60:02d}s'


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the campaign process decides


def run_local(tasks: list, workers: int, on_result) -> None:
    """Run the tasks on a local process pool (until all are done, or stopped)."""
    from concurrent.futures import as_completed, ProcessPoolExecutor
    import multiprocessing
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint,
                               mp_context=multiprocessing.get_context('spawn'))
    try:
        for fut in as_completed([pool.submit(run_one, t) for t in tasks]):
            on_result(fut.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(tasks: list, address: str, workers: int, on_result) -> None:
    """Run the tasks on a Dask cluster (address 'local': a LocalCluster on this machine)."""
    from distributed import as_completed, Client, LocalCluster
    cluster = None
    if address == 'local':
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout=30)
        except OSError as exc:
            raise SpecError(f'--cluster: cannot reach the Dask scheduler at {address} ({exc}); '
                            f'start one with `dask scheduler` and workers with `dask worker '
                            f'{address}`') from None
    futures = [client.submit(run_one, t, key=f'ship-sil-run-{t["id"]}-{time.time_ns()}',
                             pure=False) for t in tasks]
    try:
        for fut in as_completed(futures):
            on_result(fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def interrupt_runs(out: Path) -> None:
    """Stop every run_sil of this campaign that is still running (Ctrl-C of the campaign).

    The stop file keeps queued runs from starting; each running one gets SIGTERM (run_sil
    stops its nodes, finalises its bag and exits 143; one still starting up just ends) and
    leaves no result, so a resumed campaign redoes it.
    """
    (out / STOP_FILE).touch()
    for pid_file in (out / 'runs').glob('*/pid'):
        try:
            os.kill(int(pid_file.read_text()), signal.SIGTERM)
        except (OSError, ValueError):
            pass


def default_workers() -> int:
    """Return the local pool size: one run per two cores (a run keeps about two busy)."""
    return max(1, (os.cpu_count() or 2) // 2)


def parse_args(argv):
    """Parse campaign.py's arguments."""
    p = argparse.ArgumentParser(prog='campaign.py', description='Run a campaign of SIL runs '
                                '(grid or seeded random over scenario fields), locally or on a '
                                'Dask cluster, and tabulate their metrics.')
    p.add_argument('spec', type=Path, help='campaign spec (YAML); see ship_sil/campaign.py')
    p.add_argument('--out', type=Path, help='campaign directory (default: '
                   'campaigns/<name>/; an existing one of the same spec is resumed)')
    p.add_argument('--workers', type=int, default=default_workers(),
                   help=f'parallel runs (default {default_workers()}: one per two cores)')
    p.add_argument('--cluster', metavar='ADDRESS|local',
                   help='run on a Dask cluster: its scheduler address (tcp://host:8786), or '
                        '"local" for a Dask cluster of --workers processes on this machine')
    p.add_argument('--timeout', type=float, default=3600.0, metavar='S',
                   help='fail a run that takes longer than S seconds (default 3600)')
    p.add_argument('--in-process', action='store_true',
                   help='run each SIL run with run_sil.py --in-process (every node in one '
                        'process: 3-4x faster, same bags)')
    p.add_argument('--retry-failed', action='store_true', help='run failed runs again')
    p.add_argument('--overwrite', action='store_true', help='start the campaign afresh')
    p.add_argument('--dry-run', action='store_true', help='list the runs and stop')
    p.add_argument('--no-figures', action='store_true', help='skip the summary figures')
    return p.parse_args(argv)


def main(argv) -> int:
    """Run a campaign and return the exit code.

    0 when every run is finished (failed runs included), 2 for a bad spec or option (one
    line), 130 when interrupted (run the same command again to resume).
    """
    args = parse_args(argv)
    try:
        if args.workers < 1:
            raise SpecError(f'--workers: must be >= 1, got {args.workers}')
        spec = load_spec(args.spec)
        runs = expand(spec, args.spec.resolve().parent)
        out = (args.out or ROOT / 'campaigns' / spec['name']).resolve()
        campaign = Campaign(spec, runs, out)
        if args.dry_run:
            for r in runs:
                print(f'{r["id"]}  {_describe(r["overrides"])}')
            return 0
        campaign.prepare(args.overwrite)
        (out / STOP_FILE).unlink(missing_ok=True)
    except ConfigError as exc:
        print(f'campaign: {exc}', file=sys.stderr)
        return 2
    pending = campaign.pending(args.retry_failed)
    engine = f'Dask cluster {args.cluster}' if args.cluster else \
        f'local pool of {args.workers} processes'
    print(f'campaign {spec["name"]}: {len(runs)} runs, {len(runs) - len(pending)} already '
          f'finished, {len(pending)} to run on a {engine}; results in {out}', flush=True)
    progress = Progress(len(runs), len(runs) - len(pending))

    def on_result(result):
        if result['status'] != 'interrupted':
            progress.update(result)
            campaign.table()

    tasks = [campaign.task(r, args.timeout, args.in_process) for r in pending]
    stopping = []

    def on_stop(signum, frame):
        # Ctrl-C or SIGTERM: no exception in the middle of the engine; the stop file and
        # SIGTERM to the runs make every outstanding task come back at once, interrupted.
        if not stopping:
            stopping.append(signum)
            interrupt_runs(out)

    signal.signal(signal.SIGINT, on_stop)  # (also when started with SIGINT ignored)
    signal.signal(signal.SIGTERM, on_stop)
    try:
        if tasks and args.cluster:
            run_dask(tasks, args.cluster, args.workers, on_result)
        elif tasks:
            run_local(tasks, args.workers, on_result)
    except SpecError as exc:
        print(f'campaign: {exc}', file=sys.stderr)
        return 2
    code = 130 if stopping else 0
    if progress.tty:
        print()
    rows = campaign.table()
    if not args.no_figures and rows:
        from ship_sil.analysis.campaign_figures import campaign_figures
        campaign_figures(campaign, rows)
    counts = json.loads((out / 'summary.json').read_text())['verdicts']
    print(f'campaign {spec["name"]}: {len(rows)}/{len(runs)} runs finished: '
          + ', '.join(f'{n} {v}' for v, n in counts.items())
          + f'; table {out / "results.csv"}', flush=True)
    if code:
        print(f'campaign: interrupted; run the same command again to resume '
              f'({len(runs) - len(rows)} runs left)', file=sys.stderr)
    return code
