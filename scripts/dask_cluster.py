#!/usr/bin/env python3
"""Start a Dask scheduler or worker inside the project's environment, for campaigns.

    python scripts/dask_cluster.py scheduler [--port 8786 ...]     # prints its tcp:// address
    python scripts/dask_cluster.py worker tcp://HOST:8786 [--nworkers 1 --nthreads 1 ...]
    python scripts/campaign.py SPEC --cluster tcp://HOST:8786

The remaining arguments go to `dask scheduler` / `dask worker` unchanged. A worker runs SIL
runs as processes of its own, so give it one thread per process (`--nthreads 1`, the default
here) and about one process per two cores. Every worker must see the project and the campaign
directory at the same paths as the machine that runs campaign.py (a shared filesystem).
"""

from pathlib import Path
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402

if __name__ == '__main__':
    if len(sys.argv) > 1 and sys.argv[1] in ('-h', '--help'):
        print('usage: dask_cluster.py scheduler|worker [ADDRESS] [dask options]\n')
        print(__doc__.strip())
        sys.exit(0)
    _env.ensure()
    role, args = (sys.argv[1] if len(sys.argv) > 1 else ''), sys.argv[2:]
    if role == 'scheduler':
        from distributed.cli.dask_scheduler import main  # noqa: E402
    elif role == 'worker':
        from distributed.cli.dask_worker import main  # noqa: E402
        if not any(a.startswith('--nthreads') for a in args):
            args = [*args, '--nthreads', '1']
    else:
        print('dask_cluster: the first argument must be scheduler or worker', file=sys.stderr)
        sys.exit(2)
    sys.exit(main(args, prog_name=f'dask {role}'))
