"""One run of a campaign, executed by a worker (a local process or a Dask worker).

Each run is written to ``runs/<id>/scenario.yaml``. Engine ``sil`` (the default) runs it as
its own ``run_sil.py`` process, which takes a ROS domain of its own; its bag stays in
``runs/<id>/bag`` and the worker computes the run's metrics from the bag
(:mod:`ship_sil.analysis.metrics`). Engine ``offline`` runs the same scenario through the
offline closed loop (:func:`ship_sil.run.closed_loop.simulate`, the same cores, no ROS) in the
worker, turns its trajectory into the Run the bag would give
(:mod:`ship_sil.analysis.offline`) and computes the same metrics with the same function.
Either way the worker writes ``runs/<id>/result.json`` atomically; a run that fails is
recorded as failed with the reason and the campaign goes on. :func:`verdict` judges a result
against the spec's bounds.
"""

import json
import math
import os
from pathlib import Path
import subprocess
import sys
import time

ROOT = Path(__file__).resolve().parents[3]
METRIC_COLUMNS = (
    'position_settling_s', 'heading_settling_s', 'position_rms_m', 'position_max_m',
    'heading_rms_rad', 'heading_max_rad', 'final_position_m', 'final_heading_rad',
    'tau_u_rms_n', 'tau_r_rms_nm', 'time_in_saturation_s', 'position_max_first_third_m',
    'position_max_last_third_m')
#: Metric columns of some runs only: a law that crabs (the robust law) is judged against its
#: own heading reference and keeps the error against the planner's heading in planner_*; a
#: route (path kind waypoints or survey) has its cross- and along-track errors. A table has
#: them when one of its runs has them.
OPTIONAL_COLUMNS = (
    'planner_heading_rms_rad', 'planner_heading_max_rad', 'cross_track_rms_m',
    'cross_track_max_m', 'along_track_rms_m', 'along_track_max_m')
VERDICTS = ('holds', 'degraded', 'lost', 'unstable', 'failed')
ENGINES = ('sil', 'offline')
STOP_FILE = '.interrupted'  # in the campaign directory while an interrupted campaign stops


def run_one(task: dict) -> dict:
    """Run one run (a SIL run, or the offline loop) and write its result.json; return it.

    task: {'id', 'dir' (the run's directory), 'steady_after', 'bounds', 'lost_m',
    'timeout', 'engine' ('sil', the default, or 'offline'), 'campaign' (the campaign
    directory, default dir/../..: where the stop file appears)}; dir/scenario.yaml must
    exist. Never raises for a failed run.
    """
    run_dir = Path(task['dir'])
    bag = run_dir / 'bag'
    t0 = time.monotonic()
    stop = Path(task.get('campaign') or run_dir.parent.parent) / STOP_FILE
    if stop.exists():  # the campaign was interrupted
        return {'id': task['id'], 'status': 'interrupted', 'reason': 'not started',
                'metrics': {}, 'wall_s': 0.0}
    if task.get('engine', 'sil') == 'offline':
        if task.get('controller', 'paper') != 'paper' or task.get('plant', 'sim') != 'sim':
            return _write(run_dir, {'id': task['id'], 'status': 'failed', 'metrics': {},
                                    'engine': 'offline', 'reason': 'offline: the offline engine '
                                    "runs the project's laws and plant only; run this "
                                    'controller or plant with --engine sil'}, t0)
        return _write(run_dir, _run_offline(task, run_dir), t0)
    cmd = [sys.executable, str(ROOT / 'scripts' / 'run_sil.py'), '--scenario',
           str(run_dir / 'scenario.yaml'), '--out', str(bag), '--overwrite', '--log-dir',
           str(run_dir / 'logs'), '--controller', task.get('controller', 'paper')] + \
        ['--in-process'] * bool(task.get('in_process'))
    if task.get('plant', 'sim') != 'sim':  # a simulator of another project, in lockstep
        cmd += ['--plant', task['plant'], '--plant-clock', 'sim']
    result = {'id': task['id'], 'status': 'failed', 'reason': '', 'metrics': {}}
    env = {k: v for k, v in os.environ.items() if k != 'ROS_DOMAIN_ID'}  # a domain per run
    try:
        with open(run_dir / 'run.log', 'w') as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                    cwd=ROOT, start_new_session=True)
            (run_dir / 'pid').write_text(str(proc.pid))
            if stop.exists():  # interrupted while starting
                proc.terminate()
            try:
                rc = proc.wait(timeout=task.get('timeout'))
            except subprocess.TimeoutExpired:
                proc.terminate()  # run_sil stops its nodes and finalises the bag
                proc.wait(60)
                rc = None
        if rc == 0:
            result.update(status='ok', metrics=_metrics(bag, task))
        elif rc in (130, 143, -2, -15) or stop.exists():  # stopped by the interrupt: redone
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
    return _write(run_dir, result, t0)


def _write(run_dir: Path, result: dict, t0: float) -> dict:
    """Stamp the wall time and write result.json atomically (not for an interrupted run)."""
    result['wall_s'] = round(time.monotonic() - t0, 3)
    if result['status'] != 'interrupted':
        tmp = run_dir / 'result.json.tmp'
        tmp.write_text(json.dumps(result, indent=1, sort_keys=True) + '\n')
        tmp.replace(run_dir / 'result.json')
    return result


def _run_offline(task: dict, run_dir: Path) -> dict:
    """Run the scenario through the offline closed loop; return the result (not written).

    The SIL's outcomes: a run the SIL finishes is ok, with the metrics of the Run its bag
    would give; one whose simulated ship diverges or whose reference cannot go on (the SIL's
    plant or planner ends it, exit 1), or whose scenario is refused (run_sil exits 2), failed,
    with that one line as the reason.
    """
    result = {'id': task['id'], 'status': 'failed', 'reason': '', 'metrics': {},
              'engine': 'offline'}
    try:
        from ship_core.config import ConfigError
        from ship_planner.planner import PlannerError
        from ship_plant.plant import Diverged
        from ship_sil.analysis.offline import run_of_trajectory
        from ship_sil.run.closed_loop import simulate
        from ship_sil.scenario import load_scenario
        try:
            scenario = load_scenario(str(run_dir / 'scenario.yaml'))
            run = run_of_trajectory(simulate(scenario), scenario)
        except (ConfigError, Diverged, PlannerError) as exc:
            result['reason'] = f'offline: {exc}'[:300]
            return result
        result.update(status='ok', metrics=metrics_of(run, task))
    except Exception as exc:  # noqa: B902 - a campaign records every failure and goes on
        result['reason'] = f'{type(exc).__name__}: {exc}'[:300]
    return result


def _metrics(bag: Path, task: dict) -> dict:
    from ship_sil.analysis.metrics import load_run
    return metrics_of(load_run(bag), task)


def metrics_of(run, task: dict) -> dict:
    """Return the campaign's metrics of a Run (from a bag or from the offline loop)."""
    import numpy as np
    from ship_sil.analysis.metrics import metrics
    m = metrics(run, task['bounds']['position_m'], task['bounds']['heading_rad'],
                transient=task['steady_after'])
    a, fin, ce = m['after_transient'], m['final'], m['control_effort']
    err = run.position_error[run.t >= task['steady_after']]
    third = max(1, len(err) // 3)
    first, last = float(np.max(err[:third])), float(np.max(err[-third:]))
    out = {'position_settling_s': m['position_settling_s'],
           'heading_settling_s': m['heading_settling_s'],
           'position_rms_m': a['position_rms_m'], 'position_max_m': a['position_max_m'],
           'heading_rms_rad': a['heading_rms_rad'], 'heading_max_rad': a['heading_max_rad'],
           'final_position_m': fin['position_m'], 'final_heading_rad': fin['heading_rad'],
           'tau_u_rms_n': ce['tau_u_rms_n'], 'tau_r_rms_nm': ce['tau_r_rms_nm'],
           'time_in_saturation_s': ce['time_in_saturation_s'],
           'position_max_first_third_m': first, 'position_max_last_third_m': last}
    # The heading columns are against the heading the law tracked (metrics); a crabbing law
    # keeps those against the planner's, a route its cross- and along-track errors.
    out.update({c: a[c] for c in OPTIONAL_COLUMNS if c in a})
    return out


def verdict(result: dict, spec: dict) -> str:
    """Return holds / degraded / lost / unstable / failed for a run's result.

    In the window after steady_after: holds: position and heading errors stay within the
    bounds; unstable: the error grows beyond lost_m (its largest value in the last third of
    the window exceeds lost_m and twice its largest value in the first third), or is not
    finite; lost: the error does not grow but exceeds lost_m (by default 2.5 m, the paper's
    initial offset: the loop holds the ship farther from the path than where it started);
    degraded: below lost_m, but not within the bounds. (Growth alone is no verdict: under
    gusts a small error can double between the thirds of a window and still be small.)

    The heading error is the one the metrics give: against the heading the law tracked, which
    for a law that crabs (the robust law) is its own crab heading, not the planner's
    (heading_max_rad; the planner's is planner_heading_max_rad, not judged). On a route (the
    metrics have cross_track_max_m and along_track_max_m) the position error judged is the
    larger of the largest cross-track and the largest along-track error (the lag or lead of
    the time-parametrised reference is a position error too): it holds when both are below
    the position bound, and is lost when the larger exceeds lost_m. Growth (unstable) is
    judged on the distance to the reference on every path.
    """
    if result['status'] != 'ok':
        return 'failed'
    m = result['metrics']
    pos, head = m['position_max_m'], m['heading_max_rad']
    first, last = m['position_max_first_third_m'], m['position_max_last_third_m']
    if m.get('cross_track_max_m') is not None and m.get('along_track_max_m') is not None:
        cross, along = m['cross_track_max_m'], m['along_track_max_m']  # a route
        pos = max(cross, along) if not (math.isnan(cross) or math.isnan(along)) else math.nan
    if not all(math.isfinite(v) for v in (pos, head, first, last)) or \
            (last > spec['lost_m'] and last > 2.0 * first):
        return 'unstable'
    if pos < spec['bounds']['position_m'] and head < spec['bounds']['heading_rad']:
        return 'holds'
    return 'lost' if pos > spec['lost_m'] else 'degraded'
