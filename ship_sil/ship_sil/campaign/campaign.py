"""A campaign directory: its runs, their stored results, the table.

``results.csv`` (one row per run, ordered by id, no wall times, so the same campaign gives
the same table on any engine) and ``summary.json`` are rebuilt from the result files; the
figures from the table (:mod:`ship_sil.analysis.campaign_figures`). Re-running the same
command resumes: runs with a result are not run again.
"""

import csv
import json
from pathlib import Path
import shutil

from ship_sil.campaign.runs import METRIC_COLUMNS, verdict, VERDICTS
from ship_sil.campaign.spec import SpecError
from ship_sil.yaml_io import dump


class Campaign:
    """A campaign directory: its runs, their results, the table and the figures."""

    def __init__(self, spec: dict, runs: list, out: Path):
        self.spec, self.runs, self.out = spec, runs, Path(out)

    def prepare(self, overwrite: bool) -> None:
        """Create (or check, to resume) the directory and every run's scenario file."""
        index = {'name': self.spec['name'], 'spec': self.spec,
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
