"""Where the runs of a campaign execute: a local process pool or a Dask cluster.

A local process pool (the default, ``--workers``), or a Dask cluster (``--cluster
tcp://scheduler:8786``, or ``--cluster local`` for a Dask cluster on this machine). Dask:
pure-Python wheels (no raylet or object store daemons, 3 MB instead of Ray's 70 MB), a
scheduler and workers started with two commands, and plain futures for tasks that are
themselves processes. On a cluster, the campaign directory and the project must be on a
shared filesystem at the same path on every worker.
"""

import os
from pathlib import Path
import signal
import sys
import time

from ship_sil.campaign.runs import run_one, STOP_FILE
from ship_sil.campaign.spec import SpecError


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
    for pid_file in [*(out / 'runs').glob('*/pid'), *(out / 'runs').glob('*/verify/pid')]:
        try:
            os.kill(int(pid_file.read_text()), signal.SIGTERM)
        except (OSError, ValueError):
            pass


def default_workers(engine: str = 'sil') -> int:
    """Return the local pool size: one SIL run per two cores (a run keeps about two busy).

    An offline run keeps one core busy: one per core.
    """
    if engine == 'offline':
        return max(1, os.cpu_count() or 1)
    return max(1, (os.cpu_count() or 2) // 2)
