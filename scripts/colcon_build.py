#!/usr/bin/env python3
"""Build all packages with colcon into a workspace, against the project-local ROS 2 wheels.

Usage: python scripts/colcon_build.py [--base DIR]   (default: build/ and install/ here)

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


def colcon_command(base: Path) -> list:
    """Return the colcon build command line for a workspace rooted at base."""
    import numpy
    import sysconfig
    fixup = _env.ROOT / 'scripts' / 'cmake' / 'wheel_target_fixup.cmake'
    return [
        sys.executable, '-m', 'colcon', 'build', '--merge-install',
        '--base-paths', *(str(_env.ROOT / p) for p in ('ship_interfaces', *_env.PYTHON_PACKAGES)),
        '--build-base', str(base / 'build'), '--install-base', str(base / 'install'),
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
    args = parser.parse_args()
    args.base.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, CMAKE_PREFIX_PATH=sys.prefix, AMENT_PREFIX_PATH=sys.prefix,
               COLCON_LOG_PATH=str(args.base / 'log'))
    return subprocess.call(colcon_command(args.base.resolve()), env=env, cwd=args.base)


if __name__ == '__main__':
    sys.exit(main())
