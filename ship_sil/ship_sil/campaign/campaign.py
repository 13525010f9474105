"""A campaign directory: its runs, their stored results, the table.

``results.csv`` (one row per run, ordered by id, no wall times, so the same campaign gives
the same table on any engine) and ``summary.json`` are rebuilt from the result files; the
figures from the table (:mod:`ship_sil.analysis.campaign_figures`). Re-running the same
command resumes: runs with a result are not run again. A directory holds the results of one
engine (sil or offline; campaign.json names it); :meth:`Campaign.verify` re-runs runs of an
offline campaign through the SIL and compares their metrics.
"""

import csv
import json
import math
from pathlib import Path
import shutil

from ship_sil.campaign.runs import METRIC_COLUMNS, OPTIONAL_COLUMNS, verdict, VERDICTS
from ship_sil.campaign.spec import SpecError
from ship_sil.yaml_io import dump

#: The largest difference --verify accepts between a run's offline and SIL metrics (m, rad,
#: N, N m, s).
VERIFY_TOLERANCE = 1e-6


class Campaign:
    """A campaign directory: its runs, their results, the table and the figures."""

    def __init__(self, spec: dict, runs: list, out: Path, engine: str = 'sil'):
        self.spec, self.runs, self.out, self.engine = spec, runs, Path(out), engine

    def prepare(self, overwrite: bool) -> None:
        """Create (or check, to resume) the directory and every run's scenario file."""
        index = {'name': self.spec['name'], 'spec': self.spec, 'engine': self.engine,
                 'runs': [{'id': r['id'], 'overrides': r['overrides']} for r in self.runs]}
        meta = self.out / 'campaign.json'
        try:
            exists = meta.exists()
            old = json.loads(meta.read_text()) if exists and not overwrite else None
        except OSError as exc:
            raise SpecError(f'--out: cannot use {self.out} ({exc.strerror}); choose another '
                            f'directory') from None
        except ValueError:
            raise SpecError(f'--out: {meta} is damaged (not JSON); add --overwrite to start '
                            f'the campaign afresh, or choose another --out') from None
        if old is not None:
            if not isinstance(old, dict) or \
                    old.get('runs') != json.loads(json.dumps(index['runs'])) or \
                    old.get('spec') != json.loads(json.dumps(self.spec)):
                raise SpecError(f'--out: {self.out} holds a different campaign; choose another '
                                f'--out or add --overwrite')
            if old.get('engine', 'sil') != self.engine:
                raise SpecError(f'--engine {self.engine}: {self.out} holds the results of '
                                f'--engine {old.get("engine", "sil")}; choose another --out or '
                                f'add --overwrite')
        elif self.out.is_dir() and any(self.out.iterdir()) and not overwrite:
            raise SpecError(f'--out: {self.out} exists and is not a campaign; choose another')
        elif self.out.exists() and not self.out.is_dir():
            raise SpecError(f'--out: {self.out} is a file, not a directory; choose another')
        try:
            if overwrite and self.out.exists():
                shutil.rmtree(self.out)
            (self.out / 'runs').mkdir(parents=True, exist_ok=True)
            meta.write_text(json.dumps(index, indent=1, sort_keys=True) + '\n')
            for r in self.runs:
                d = self.out / 'runs' / r['id']
                d.mkdir(exist_ok=True)
                (d / 'scenario.yaml').write_text(dump(r['scenario'], sort_keys=False))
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

    def task(self, run: dict, timeout: float, in_process: bool = False,
             engine: str = None, verify: bool = False) -> dict:
        """Return the worker's task of a run (in_process: run_sil.py --in-process).

        engine: 'sil' or 'offline' (default: the campaign's); verify: the SIL run of an
        offline campaign's run, in runs/<id>/verify/ (:meth:`verify_dir`).
        """
        run_dir = self.verify_dir(run['id']) if verify else self.out / 'runs' / run['id']
        return {'id': run['id'], 'dir': str(run_dir.resolve()),
                'steady_after': float(self.spec['steady_after']),
                'bounds': self.spec['bounds'], 'lost_m': float(self.spec['lost_m']),
                'timeout': timeout, 'in_process': in_process,
                'controller': run.get('controller', 'paper'), 'plant': run.get('plant', 'sim'),
                'engine': engine or self.engine, 'campaign': str(self.out.resolve())}

    def verify_dir(self, run_id: str) -> Path:
        """Return the directory of the SIL run that verifies an offline run."""
        return self.out / 'runs' / run_id / 'verify'

    def worst(self, n: int) -> list:
        """Return the n finished runs with the largest position_max_m (not finite first)."""
        def key(r):
            v = self.result(r['id'])['metrics']['position_max_m']
            return -math.inf if v is None or math.isnan(v) else -v
        done = [r for r in self.runs if (self.result(r['id']) or {}).get('status') == 'ok']
        return sorted(done, key=key)[:n]

    def prepare_verify(self, runs: list) -> list:
        """Create runs/<id>/verify/ with the run's scenario; return the runs without a result."""
        pending = []
        for r in runs:
            d = self.verify_dir(r['id'])
            d.mkdir(exist_ok=True)
            shutil.copyfile(self.out / 'runs' / r['id'] / 'scenario.yaml', d / 'scenario.yaml')
            if not (d / 'result.json').exists():
                pending.append(r)
        return pending

    def verify(self, runs: list) -> dict:
        """Compare the offline results of runs with their SIL runs; write verify.json.

        Returns {'runs': [ids], 'status': [ids whose status differs], 'missing': [ids without
        a SIL result], 'columns': {metric: {'max_abs_diff', 'run'}}}; two infinite values of
        the same sign, or two NaN, are equal (difference 0).
        """
        report = {'runs': [r['id'] for r in runs], 'status': [], 'missing': [],
                  'columns': {c: {'max_abs_diff': 0.0, 'run': ''} for c in METRIC_COLUMNS}}
        for r in runs:
            path = self.verify_dir(r['id']) / 'result.json'
            if not path.exists():
                report['missing'].append(r['id'])
                continue
            sil, off = json.loads(path.read_text()), self.result(r['id'])
            if sil['status'] != off['status']:
                report['status'].append(r['id'])
                continue
            optional = [c for c in OPTIONAL_COLUMNS if c in off['metrics'] or c in sil['metrics']]
            for c in (*METRIC_COLUMNS, *optional):
                d = _difference(off['metrics'].get(c), sil['metrics'].get(c))
                col = report['columns'].setdefault(c, {'max_abs_diff': 0.0, 'run': ''})
                if d > col['max_abs_diff']:
                    col.update(max_abs_diff=d, run=r['id'])
        tmp = self.out / 'verify.json.tmp'
        tmp.write_text(json.dumps(report, indent=1) + '\n')
        tmp.replace(self.out / 'verify.json')
        return report

    def table(self) -> list:
        """Write results.csv and summary.json from the result files; return the rows."""
        fields = sorted({f for r in self.runs for f in r['overrides']})
        results = [(r, self.result(r['id'])) for r in self.runs]
        results = [(r, res) for r, res in results if res is not None]
        # The columns of some runs only (a crabbing law, a route), when a run has them; empty
        # in the rows of the others.
        metric_columns = [*METRIC_COLUMNS, *(c for c in OPTIONAL_COLUMNS
                                             if any(c in res['metrics'] for _, res in results))]
        rows = []
        for r, res in results:
            row = {'run': r['id'], 'status': res['status'], 'verdict': verdict(res, self.spec),
                   'reason': res['reason'], 'seed': r['scenario']['seed']}
            row.update({f: r['overrides'].get(f, '') for f in fields})
            row.update({c: res['metrics'].get(c, '') for c in metric_columns})
            row['bag'] = f'runs/{r["id"]}/bag' if res['status'] == 'ok' and \
                res.get('engine', 'sil') == 'sil' else ''  # an offline run has no bag
            rows.append(row)
        columns = ['run', 'status', 'verdict', 'reason', 'seed', *fields, *metric_columns,
                   'bag']
        tmp = self.out / 'results.csv.tmp'
        with open(tmp, 'w', newline='') as f:
            w = csv.DictWriter(f, columns)
            w.writeheader()
            for row in rows:
                w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})
        tmp.replace(self.out / 'results.csv')
        counts = {v: sum(1 for row in rows if row['verdict'] == v) for v in VERDICTS}
        summary = {'name': self.spec['name'], 'engine': self.engine, 'runs': len(self.runs),
                   'finished': len(rows), 'verdicts': counts, 'bounds': self.spec['bounds'],
                   'steady_after_s': self.spec['steady_after']}
        (self.out / 'summary.json').write_text(json.dumps(summary, indent=1) + '\n')
        return rows


def _difference(a, b) -> float:
    """Return |a - b|: 0 for equal values (infinities, NaN), inf for None against a number."""
    if a is None or b is None:
        return 0.0 if a is b else math.inf
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    d = abs(a - b)
    return math.inf if math.isnan(d) else d
