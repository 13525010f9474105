#!/usr/bin/env python3
"""Run the whole test suite (unit, lint, integration over real DDS) inside the environment.

Usage: python scripts/run_tests.py [pytest arguments]

The first run sets up the project-local environment (see scripts/_env.py). The tests run in
one pytest-xdist worker per core (at most 4), each test file in one worker (``-n N --dist
loadfile``; every test that starts ROS 2 processes has a ROS domain of its own); ``-n 0``
runs them in this process (as does an environment without pytest-xdist). Exits non-zero
when a test fails or when no test ran at all.
"""

import importlib.util
import os
from pathlib import Path
import subprocess
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402


def main() -> int:
    kind = _env.ensure()
    args = sys.argv[1:]
    chosen = any(a == '-n' or a.startswith(('-n', '--numprocesses')) for a in args)
    workers = [] if chosen or importlib.util.find_spec('xdist') is None else \
        ['-n', str(max(1, min(os.cpu_count() or 1, 4))), '--dist', 'loadfile']
    cmd = [sys.executable, '-m', 'pytest', '-ra', '-p', 'no:cacheprovider', *workers, *args]
    env = dict(os.environ, ROS_PYTHON_CHECK_FIELDS='1', PYTHONDONTWRITEBYTECODE='1')
    print(f'run_tests: environment: {kind}; {" ".join(cmd[2:])}', flush=True)
    rc = subprocess.call(cmd, cwd=_env.ROOT, env=env)
    if rc == 5:
        print('run_tests: no test was collected; that counts as a failure', file=sys.stderr)
        return 1
    return rc


if __name__ == '__main__':
    sys.exit(main())
