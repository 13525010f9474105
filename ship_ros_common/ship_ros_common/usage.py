"""The command line a node has of its own: ``--help``, and nothing else before ``--ros-args``.

A node's parameters go after ``--ros-args`` (``-p NAME:=VALUE``, ``--params-file FILE``).
``--help`` prints how to start it and every parameter with its default and description, read
as text from the node's parameters file (``share/<package>/config/<node>.yaml`` once
installed, ``<package>/config/<node>.yaml`` in the source tree; test_node_configs.py checks
each file against its node): the node is not built, so nothing starts and no port is bound.
"""

import os
from pathlib import Path
import sys
from typing import Optional


def config_file(package: str, name: str, module_file: str) -> Path:
    """Return the parameters file of node name of package (installed, else in the sources)."""
    try:
        from ament_index_python.packages import get_package_share_directory
        path = Path(get_package_share_directory(package)) / 'config' / f'{name}.yaml'
        if path.is_file():
            return path
    except (ImportError, LookupError, ValueError):
        pass
    for parent in Path(module_file).resolve().parents:  # <package>/<package>/.../module.py
        path = parent / 'config' / f'{name}.yaml'
        if path.is_file() or parent.name == package and (parent / 'package.xml').is_file():
            return path
    return Path(module_file).resolve().parents[1] / 'config' / f'{name}.yaml'


def usage(prog: str, path: Path, summary: str, required: str = '') -> str:
    """Return the --help text of a node: how to start it, then its parameters from path."""
    params, comment = [], ''
    try:
        for line in path.read_text(encoding='utf-8').splitlines():
            text = line.strip()
            if line.startswith('    #'):
                comment = text.lstrip('# ')
            elif line.startswith('    ') and not line.startswith('     ') and ':' in text:
                key, _, value = text.partition(':')
                params.append(f'  {key} (default {value.strip() or "a list, see the file"}): '
                              f'{comment}')
    except OSError:
        params = [f'  (the parameters file {path} is missing)']
    return '\n'.join([
        f'usage: {prog} [--help] [--ros-args {required}[-p NAME:=VALUE ...] '
        f'[--params-file FILE] [-r __ns:=/ship]]', '', summary, '',
        'parameters (each with --ros-args -p NAME:=VALUE, or all from a file with --ros-args '
        f'--params-file FILE; the defaults are in {path}):', *params])


def own_arguments(argv, package: str, name: str, module_file: str, summary: str,
                  required: str = '') -> Optional[int]:
    """Handle what comes before --ros-args: return an exit code to stop with, or None to run.

    ``-h``/``--help``: print the usage, 0. Anything else: one line saying where parameters go,
    2.
    """
    from rclpy.utilities import remove_ros_args
    argv = sys.argv if argv is None else argv
    prog = os.path.basename(argv[0]) if argv else name
    own = remove_ros_args(argv)[1:]
    if any(a in ('-h', '--help') for a in own):
        print(usage(prog, config_file(package, name, module_file), summary, required))
        return 0
    if own:
        print(f'{prog}: unknown argument {own[0]!r}; parameters go after --ros-args (e.g. '
              f'--ros-args -p NAME:=VALUE); --help lists them', file=sys.stderr)
        return 2
    return None
