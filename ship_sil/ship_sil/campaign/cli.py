"""The command line of ``python scripts/campaign.py SPEC`` (the spec: :mod:`.spec`)."""

import argparse
import json
import math
from pathlib import Path
import signal
import sys

from ship_core.config import ConfigError
from ship_sil.campaign.campaign import Campaign, VERIFY_TOLERANCE
from ship_sil.campaign.engines import default_workers, interrupt_runs, Progress, run_dask
from ship_sil.campaign.engines import run_local
from ship_sil.campaign.runs import ENGINES, ROOT, STOP_FILE
from ship_sil.campaign.spec import describe, expand, load_spec, SpecError


def parse_args(argv):
    """Parse campaign.py's arguments."""
    p = argparse.ArgumentParser(prog='campaign.py', description='Run a campaign of SIL runs '
                                '(grid or seeded random over scenario fields), locally or on a '
                                'Dask cluster, and tabulate their metrics.')
    p.add_argument('spec', type=Path, help='campaign spec (YAML); see docs/campaigns.md')
    p.add_argument('--out', type=Path, help='campaign directory (default: '
                   'campaigns/<name>/; an existing one of the same spec is resumed)')
    p.add_argument('--engine', choices=ENGINES, default='sil',
                   help='sil (default): every run a full run_sil.py run and its bag; offline: '
                        'the same runs through the offline closed loop (the same cores, no ROS; '
                        'the same metrics and table, in minutes)')
    p.add_argument('--verify', type=int, default=0, metavar='N',
                   help='with --engine offline: then re-run the N runs of the largest '
                        'position_max_m through the SIL (runs/<id>/verify/), print the largest '
                        f'difference of every metric, exit 1 if one exceeds {VERIFY_TOLERANCE:g}')
    p.add_argument('--workers', type=int, default=None,
                   help=f'parallel runs (default: {default_workers()} for sil, one per two '
                        f'cores; {default_workers("offline")} for offline, one per core)')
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
    line), 130 when interrupted (run the same command again to resume); with --verify, 1 when
    a verified run's SIL metrics differ from the offline ones by more than VERIFY_TOLERANCE
    (or its status differs).
    """
    args = parse_args(argv)
    try:
        if args.workers is not None and args.workers < 1:
            raise SpecError(f'--workers: must be >= 1, got {args.workers}')
        if args.verify < 0:
            raise SpecError(f'--verify: must be >= 0 runs, got {args.verify}')
        if args.verify and args.engine != 'offline':
            raise SpecError('--verify: checks an offline campaign against the SIL; add '
                            '--engine offline')
        if not (math.isfinite(args.timeout) and args.timeout > 0):
            raise SpecError(f'--timeout: must be a positive number of seconds, got '
                            f'{args.timeout:g}')
        spec = load_spec(args.spec)
        runs = expand(spec, args.spec.resolve().parent)
        foreign = sorted({r['controller'] for r in runs if r['controller'] != 'paper'})
        if foreign and args.engine == 'offline':
            raise SpecError(f"--engine offline: runs the project's laws only, and the spec "
                            f'names a controller of another project ({foreign[0]!r}); use '
                            f'--engine sil, or leave controller out of the grid')
        plants = sorted({r.get('plant', 'sim') for r in runs} - {'sim'})
        if plants and args.engine == 'offline':
            raise SpecError(f"--engine offline: runs the project's plant only, and the spec "
                            f'names a simulator of another project ({plants[0]!r}); use '
                            f'--engine sil, or leave plant out of the grid')
        if plants and args.in_process:
            raise SpecError("--in-process: runs the project's nodes only, and the spec names "
                            'a simulator of another project; drop --in-process')
        out = (args.out or ROOT / 'campaigns' / spec['name']).resolve()
        campaign = Campaign(spec, runs, out, args.engine)
        if args.dry_run:
            for r in runs:
                print(f'{r["id"]}  {describe(r["overrides"])}')
            return 0
        campaign.prepare(args.overwrite)
        (out / STOP_FILE).unlink(missing_ok=True)
    except ConfigError as exc:
        print(f'campaign: {exc}', file=sys.stderr)
        return 2
    pending = campaign.pending(args.retry_failed)
    workers = args.workers or default_workers(args.engine)
    engine = f'Dask cluster {args.cluster}' if args.cluster else \
        f'local pool of {workers} processes'
    how = ' offline (no ROS)' if args.engine == 'offline' else ''
    print(f'campaign {spec["name"]}: {len(runs)} runs, {len(runs) - len(pending)} already '
          f'finished, {len(pending)} to run{how} on a {engine}; results in {out}', flush=True)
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
        _execute(tasks, args, workers, on_result)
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
    if args.verify:
        try:
            code = _verify(campaign, args, stopping)
        except SpecError as exc:
            print(f'campaign: {exc}', file=sys.stderr)
            return 2
    return code


def _execute(tasks: list, args, workers: int, on_result) -> None:
    if tasks and args.cluster:
        run_dask(tasks, args.cluster, workers, on_result)
    elif tasks:
        run_local(tasks, workers, on_result)


def _verify(campaign: Campaign, args, stopping: list) -> int:
    """Re-run the --verify worst runs through the SIL, print the differences; the exit code."""
    worst = campaign.worst(args.verify)
    pending = campaign.prepare_verify(worst)
    workers = args.workers or default_workers('sil')
    print(f'verify: {len(worst)} runs of the largest position_max_m through the SIL '
          f'({", ".join(r["id"] for r in worst) or "none finished"}; {len(pending)} to run, '
          f'results in runs/<id>/verify/)', flush=True)
    progress = Progress(len(worst), len(worst) - len(pending))

    def on_result(result):
        if result['status'] != 'interrupted':
            progress.update(result)

    _execute([campaign.task(r, args.timeout, args.in_process, engine='sil', verify=True)
              for r in pending], args, workers, on_result)
    if progress.tty:
        print()
    if stopping:
        print('campaign: verification interrupted; run the same command again to resume it',
              file=sys.stderr)
        return 130
    report = campaign.verify(worst)
    width = max(map(len, report['columns']))
    print(f'verify: largest |offline - SIL| of {len(worst) - len(report["missing"])} runs '
          f'(verify.json):', flush=True)
    for c, col in report['columns'].items():  # METRIC_COLUMNS, then those of some runs
        print(f'  {c:<{width}}  {col["max_abs_diff"]:.3g}'
              + (f'  (run {col["run"]})' if col['run'] else ''))
    worst_diff = max(col['max_abs_diff'] for col in report['columns'].values())
    bad = [c for c, col in report['columns'].items() if col['max_abs_diff'] > VERIFY_TOLERANCE]
    for what, ids in (('a different status (ok/failed)', report['status']),
                      ('no SIL result', report['missing'])):
        if ids:
            print(f'verify: runs {", ".join(ids)} have {what}', file=sys.stderr)
    if bad or report['status'] or report['missing']:
        if bad:
            print(f'verify: {", ".join(bad)} differ by more than {VERIFY_TOLERANCE:g} '
                  f'(largest {worst_diff:.3g})', file=sys.stderr)
        return 1
    print(f'verify: every metric agrees within {VERIFY_TOLERANCE:g} (largest difference '
          f'{worst_diff:.3g})', flush=True)
    return 0
