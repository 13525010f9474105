#!/usr/bin/env python3
"""Build all packages with colcon into a workspace, against the project-local ROS 2 wheels.

Usage: python scripts/colcon_build.py [--base DIR] [--packages-up-to PKG ...]
       (default: every package, into build/ and install/ here)

``--packages-up-to ship_controller ship_planner ship_vessel_driver`` builds what goes on a
vessel, with the packages those depend on and nothing else (not the simulator ``ship_plant``,
not the SIL tooling ``ship_sil``).

With a ROS 2 Jazzy installation from the ROS apt repository, use plain
``colcon build`` instead; this script adds only what the PyPI wheels need (see
scripts/cmake/wheel_target_fixup.cmake). Afterwards, in a shell with the environment of
``.venv`` (its ``bin/`` on PATH), ``source install/setup.sh`` gives a sourced workspace that
``scripts/run_sil.py`` and ``scripts/run_tests.py`` use as it is.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _env  # noqa: E402


PACKAGES = ('ship_interfaces', *_env.PYTHON_PACKAGES)


def colcon_command(base: Path, up_to=()) -> list:
    """Return the colcon build command line for a workspace rooted at base.

    up_to: build only these packages and their dependencies (colcon's --packages-up-to).
    """
    import numpy
    import sysconfig
    fixup = _env.ROOT / 'scripts' / 'cmake' / 'wheel_target_fixup.cmake'
    return [
        sys.executable, '-m', 'colcon', 'build', '--merge-install',
        '--base-paths', *(str(_env.ROOT / p) for p in PACKAGES),
        '--build-base', str(base / 'build'), '--install-base', str(base / 'install'),
        *(['--packages-up-to', *up_to] if up_to else []),
        '--cmake-args', f'-DPython3_EXECUTABLE={sys.executable}', '-DBUILD_TESTING=OFF',
        f'-DCMAKE_PROJECT_INCLUDE={fixup}',
        f'-DSHIP_PYTHON_INCLUDE_DIR={sysconfig.get_paths()["include"]}',
        f'-DSHIP_NUMPY_INCLUDE_DIR={numpy.get_include()}',
    ]


def main() -> int:
    _env.ensure()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--base', type=Path, default=_env.ROOT,
                        help='directory to hold build/, install/ and log/')
    parser.add_argument('--packages-up-to', nargs='+', default=(), metavar='PKG',
                        help='build only these packages and what they depend on')
    args = parser.parse_args()
    unknown = [p for p in args.packages_up_to if p not in PACKAGES]
    if unknown:
        print(f'colcon_build: unknown package {unknown[0]!r}; the packages are '
              f'{", ".join(PACKAGES)}', file=sys.stderr)
        return 2
    args.base.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, CMAKE_PREFIX_PATH=sys.prefix, AMENT_PREFIX_PATH=sys.prefix,
               COLCON_LOG_PATH=str(args.base / 'log'))
    return subprocess.call(colcon_command(args.base.resolve(), args.packages_up_to), env=env,
                           cwd=args.base)


if __name__ == '__main__':
    sys.exit(main())
