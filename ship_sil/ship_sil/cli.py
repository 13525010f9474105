"""Command line of scripts/run_sil.py."""

import argparse
import os
import subprocess
import sys
import time

from ship_sil.isolation import isolated_env


def smoke(count: int = 200, timeout: float = 30.0) -> int:
    """Start a talker and a listener process and check that every message crosses DDS."""
    env = isolated_env()
    t0 = time.monotonic()
    common = ['--count', str(count), '--timeout', str(timeout)]
    listener = subprocess.Popen([sys.executable, '-m', 'ship_sil.smoke', 'listener', *common],
                                env=env)
    talker = subprocess.Popen([sys.executable, '-m', 'ship_sil.smoke', 'talker', *common],
                              env=env)
    try:
        rc_l = listener.wait(timeout + 10)
        rc_t = talker.wait(10)
    except (subprocess.TimeoutExpired, KeyboardInterrupt):
        for p in (listener, talker):
            p.kill()
            p.wait()
        print('run_sil: smoke test did not finish', file=sys.stderr)
        return 1
    ok = rc_l == 0 and rc_t == 0
    import ship_interfaces
    print(f'run_sil: smoke test {"passed" if ok else "FAILED"}: {count} messages talker -> '
          f'listener over DDS in ROS domain {env["ROS_DOMAIN_ID"]} '
          f'(rmw {os.environ.get("RMW_IMPLEMENTATION", "default")}), '
          f'{time.monotonic() - t0:.1f} s; environment: {os.environ.get("SHIP_SIL_ENV")}, '
          f'ship_interfaces from {os.path.dirname(ship_interfaces.__file__)}')
    return 0 if ok else 1


def main(argv) -> int:
    """Parse the arguments and run."""
    parser = argparse.ArgumentParser(prog='run_sil.py', description=__doc__)
    parser.add_argument('--smoke', action='store_true',
                        help='only check that two processes talk over DDS, then exit')
    parser.parse_args(argv)
    return smoke()
