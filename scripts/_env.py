"""Project environment: find or build ROS 2 Jazzy for the scripts, then run inside it.

Every entry script (run_sil.py, run_tests.py, ...) calls :func:`ensure` first. It returns when
the process already runs inside a usable environment; otherwise it makes one and re-executes
the script inside it. Two kinds of environment are used:

* **A sourced ROS 2 Jazzy workspace**: ``ROS_DISTRO=jazzy`` and ``ship_interfaces`` found on
  ``AMENT_PREFIX_PATH`` (for example after ``colcon build`` and ``source install/setup.bash``).
  The script then runs with the current interpreter and nothing is built.
* **The project-local environment** ``.venv/`` (git-ignored): a virtualenv with the exact
  versions of ``requirements.lock`` (ROS 2 Jazzy as PyPI wheels), plus ``ship_interfaces``
  built with its rosidl generators into ``.venv/overlay``. It is (re)built when missing, when
  the lock file changed, or when a previous set-up did not finish; the interfaces are rebuilt
  when any file of ``ship_interfaces/`` changed. Set-up output goes to ``log/setup.log``.

Both kinds get the same isolation: each process tree picks a ROS domain of its own (see
``ship_sil.run.isolation``) and discovery stays on this host unless the user set
``ROS_AUTOMATIC_DISCOVERY_RANGE`` or ``ROS_DOMAIN_ID`` explicitly.

Only the standard library is used here: this module runs before any dependency exists.
"""

import hashlib
import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import time
from typing import NoReturn

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / '.venv'
OVERLAY = VENV / 'overlay'
BUILD = VENV / 'build' / 'ship_interfaces'
LOCK = ROOT / 'requirements.lock'
LOG_DIR = ROOT / 'log'
LOG = LOG_DIR / 'setup.log'
MARKER = VENV / 'ship-env.json'
STAMP = OVERLAY / 'ship-interfaces.stamp'
INTERFACES = ROOT / 'ship_interfaces'
# Pure-Python ament packages, used from the source tree (like `colcon build --symlink-install`).
PYTHON_PACKAGES = ('ship_core', 'ship_ros_common', 'ship_plant', 'ship_planner',
                   'ship_controller', 'ship_sil',
                   'ship_vessel_driver', 'ship_allocator', 'ship_trials')
# Example packages of other projects' nodes (docs/controller_interface.md), on the path of the
# environment so that `{python} -m los_autopilot.node` runs them from the source tree too.
EXAMPLE_PACKAGES = ('examples/los_autopilot', 'examples/faulty_controller',
                    'examples/twin_hull_plant')
SUPPORTED_PYTHON = ((3, 10), (3, 13))  # the ROS 2 Jazzy wheels exist for CPython 3.10-3.13
ENV_FLAG = 'SHIP_SIL_ENV'  # set to the kind of environment once a process runs inside one
# Bump when the layout of the environment changes so that old ones are rebuilt.
ENV_FORMAT = 1


class SetupError(Exception):
    """A set-up failure with a one-line message that names the problem and the fix."""


def _fail(message: str) -> NoReturn:
    sys.stderr.write(f'ship-sil: {message}\n')
    raise SystemExit(2)


def check_python(version=None) -> None:
    """Raise SetupError when this interpreter cannot run the ROS 2 Jazzy wheels."""
    version = tuple(version or sys.version_info[:2])
    low, high = SUPPORTED_PYTHON
    if not (low <= version <= high):
        raise SetupError(
            f'Python {version[0]}.{version[1]} is not supported: ROS 2 Jazzy wheels exist for '
            f'Python {low[0]}.{low[1]} to {high[0]}.{high[1]}; run the script with one of '
            f'those (e.g. python3.11 scripts/{Path(sys.argv[0]).name})')


def file_digest(paths) -> str:
    """Return a SHA-256 over the names and contents of the given files, in sorted order."""
    h = hashlib.sha256()
    for p in sorted(Path(p) for p in paths):
        h.update(str(p.relative_to(ROOT) if p.is_relative_to(ROOT) else p).encode())
        h.update(b'\0')
        h.update(p.read_bytes())
        h.update(b'\0')
    return h.hexdigest()


def interfaces_digest(source: Path = INTERFACES) -> str:
    """Return the digest of every file of the interface package (msg files included)."""
    files = [p for p in source.rglob('*') if p.is_file()]
    fixup = Path(__file__).parent / 'cmake' / 'wheel_target_fixup.cmake'
    return file_digest(files + [LOCK, fixup])


def env_fingerprint() -> dict:
    """Return what the project-local environment must have been built from to be reused."""
    return {
        'format': ENV_FORMAT,
        'lock': file_digest([LOCK]),
        'base_python': os.path.realpath(sys.executable),
        'python_version': list(sys.version_info[:3]),
    }


def venv_is_complete(marker: Path = MARKER) -> bool:
    """Tell whether the environment's marker exists and matches this lock and interpreter."""
    try:
        data = json.loads(marker.read_text())
    except (OSError, ValueError):
        return False
    return data == env_fingerprint() and (marker.parent / 'bin' / 'python').exists()


def diagnose_pip_failure(log_text: str) -> str:
    """Turn the tail of a failed pip run into a one-line reason and fix."""
    network = ('Failed to establish a new connection', 'Temporary failure in name resolution',
               'Network is unreachable', 'Name or service not known', 'ConnectionError',
               'Read timed out', 'Max retries exceeded', 'ProxyError')
    if any(n in log_text for n in network):
        return ('cannot reach the Python package index to install the pinned dependencies; '
                'check the network connection (or set PIP_INDEX_URL to a reachable mirror)')
    m = re.search(r'No matching distribution found for (\S+)', log_text)
    if m:
        return (f'the package index has no {m.group(1)} for Python '
                f'{sys.version_info[0]}.{sys.version_info[1]} on this platform; use a '
                f'supported Python (3.10-3.13, x86_64/aarch64 Linux) or fix requirements.lock')
    if 'No space left on device' in log_text:
        return 'no space left on device while installing; free some disk space'
    return 'installing the pinned dependencies failed'


def _venv_python() -> Path:
    return VENV / 'bin' / 'python'


class _Progress:
    """One status line that is rewritten in place on a terminal and printed once otherwise."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.t0 = time.monotonic()
        self.last = ''

    def step(self, text: str) -> None:
        line = f'  [{time.monotonic() - self.t0:5.1f} s] {text}'
        if self.tty:
            sys.stderr.write('\r\033[K' + line)
            sys.stderr.flush()
        elif text.split(':')[0] != self.last.split(':')[0]:
            sys.stderr.write(line + '\n')  # not a terminal: one line per stage, no counters
        self.last = text

    def done(self) -> None:
        if self.tty:
            sys.stderr.write('\n')


def _run_logged(cmd, log, progress: _Progress, label: str, env=None, count=None) -> int:
    """Run cmd with its output appended to log; show label and a counter of matching lines."""
    log.write(f'\n$ {" ".join(str(c) for c in cmd)}\n')
    log.flush()
    n = 0
    progress.step(label)
    proc = subprocess.Popen([str(c) for c in cmd], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=env, text=True, cwd=ROOT)
    for line in proc.stdout:
        log.write(line)
        if count and line.startswith(count[0]):
            n += 1
            progress.step(f'{label}: {n}/{count[1]}')
    rc = proc.wait()
    log.flush()
    return rc


def _lock_size() -> int:
    return sum(1 for line in LOCK.read_text().splitlines()
               if line.strip() and not line.lstrip().startswith('#'))


def build_venv(progress: _Progress, log) -> None:
    """Create .venv from scratch and install requirements.lock into it."""
    if VENV.exists():
        shutil.rmtree(VENV)
    rc = _run_logged([sys.executable, '-m', 'venv', VENV], log, progress,
                     'creating the virtual environment')
    if rc != 0:
        raise SetupError('creating the virtual environment failed (is the venv module of '
                         'this Python installed? on Debian: apt-get install python3-venv)')
    env = dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK='1', PIP_PROGRESS_BAR='off')
    rc = _run_logged([_venv_python(), '-m', 'pip', 'install', '--no-deps', '-r', LOCK],
                     log, progress, 'installing pinned dependencies', env=env,
                     count=('Collecting', _lock_size()))
    if rc != 0:
        log.flush()
        raise SetupError(diagnose_pip_failure(LOG.read_text(errors='replace')[-20000:]))


def find_compilers(env=os.environ) -> tuple:
    """Return the C and C++ compilers cmake will use, or raise SetupError naming the fix."""
    cc = env.get('CC') or shutil.which('cc') or shutil.which('gcc') or shutil.which('clang')
    cxx = env.get('CXX') or shutil.which('c++') or shutil.which('g++') or shutil.which('clang++')
    missing = [name for name, path in (('C', cc), ('C++', cxx))
               if not path or not shutil.which(path)]
    if missing:
        raise SetupError(
            f'no {" and no ".join(missing)} compiler found, needed to build ship_interfaces; '
            f'install one (Debian/Ubuntu: apt-get install build-essential) or set CC/CXX')
    return shutil.which(cc), shutil.which(cxx)


def _venv_paths() -> dict:
    """Return include and site-packages paths of the venv interpreter."""
    out = subprocess.run(
        [_venv_python(), '-c',
         'import json, sysconfig, numpy; print(json.dumps({"include": '
         'sysconfig.get_paths()["include"], "numpy": numpy.get_include(), '
         '"purelib": sysconfig.get_paths()["purelib"]}))'],
        capture_output=True, text=True, env=_runtime_env(check_overlay=False), check=True)
    return json.loads(out.stdout)


def build_interfaces(progress: _Progress, log) -> None:
    """Build and install ship_interfaces into .venv/overlay with cmake and rosidl.

    The stamp records the sources as they were when the build began: a file changed during
    the build makes the next run build again.
    """
    digest = interfaces_digest()
    cc, cxx = find_compilers()
    for d in (OVERLAY, BUILD):
        if d.exists():
            shutil.rmtree(d)
    paths = _venv_paths()
    cmake = VENV / 'bin' / 'cmake'
    env = _runtime_env(check_overlay=False)
    env.update(CMAKE_PREFIX_PATH=str(VENV), AMENT_PREFIX_PATH=str(VENV), CC=cc, CXX=cxx)
    steps = [
        ('configuring ship_interfaces', [
            cmake, '-S', INTERFACES, '-B', BUILD, f'-DCMAKE_INSTALL_PREFIX={OVERLAY}',
            f'-DPython3_EXECUTABLE={_venv_python()}', '-DBUILD_TESTING=OFF',
            '-DCMAKE_BUILD_TYPE=Release',
            f'-DCMAKE_PROJECT_INCLUDE={ROOT / "scripts" / "cmake" / "wheel_target_fixup.cmake"}',
            f'-DSHIP_PYTHON_INCLUDE_DIR={paths["include"]}',
            f'-DSHIP_NUMPY_INCLUDE_DIR={paths["numpy"]}']),
        ('compiling ship_interfaces', [cmake, '--build', BUILD, '-j', str(os.cpu_count() or 2)]),
        ('installing ship_interfaces', [cmake, '--install', BUILD]),
    ]
    for label, cmd in steps:
        if _run_logged(cmd, log, progress, label, env=env) != 0:
            raise SetupError(f'building ship_interfaces failed while {label}; see {LOG}')
    STAMP.write_text(digest + '\n')


def _site_packages(prefix: Path) -> Path:
    ver = f'python{sys.version_info[0]}.{sys.version_info[1]}'
    return prefix / 'lib' / ver / 'site-packages'


def _runtime_env(check_overlay: bool = True) -> dict:
    """Return os.environ extended for running inside the project-local environment."""
    env = dict(os.environ)
    site = _site_packages(VENV)
    libs = [str(OVERLAY / 'lib'), str(VENV / 'lib')]
    libs += sorted(str(p) for p in site.glob('ros_*.libs'))
    old = [p for p in env.get('LD_LIBRARY_PATH', '').split(os.pathsep) if p and p not in libs]
    env['LD_LIBRARY_PATH'] = os.pathsep.join(libs + old)
    # The wheels' .pth bootstrapper would compute the same library path and re-exec every
    # interpreter once; it is set here already, so tell it so.
    env['_ROS_WHEELS_BOOTSTRAP_COMPLETE'] = '1'
    pypath = [str(_site_packages(OVERLAY))] + \
        [str(ROOT / p) for p in PYTHON_PACKAGES + EXAMPLE_PACKAGES]
    old = [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p and p not in pypath]
    env['PYTHONPATH'] = os.pathsep.join(pypath + old)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join([str(OVERLAY), str(VENV)])
    env['PATH'] = os.pathsep.join([str(VENV / 'bin'), env.get('PATH', '')])
    env['VIRTUAL_ENV'] = str(VENV)
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env.pop('PYTHONHOME', None)
    return env


#: Python modules the scripts need besides ROS itself.
RUNTIME_MODULES = ('numpy', 'scipy', 'yaml', 'mcap', 'mcap_ros2', 'rosbags', 'pytest', 'flake8')


def _sourced_workspace() -> bool:
    """Tell whether a sourced ROS 2 Jazzy workspace already provides ship_interfaces.

    That is: ship_interfaces is on AMENT_PREFIX_PATH (a built and sourced colcon workspace)
    and this interpreter can import rclpy. ROS_DISTRO, when set, must be jazzy (it is not set
    when the underlay is the PyPI wheels).
    """
    import importlib.util
    found = any(
        prefix and Path(prefix, 'share', 'ament_index', 'resource_index', 'packages',
                        'ship_interfaces').exists()
        for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep))
    if not found:
        return False
    distro = os.environ.get('ROS_DISTRO')
    if distro not in (None, 'jazzy'):
        raise SetupError(f'a ROS 2 "{distro}" environment is sourced, but this project needs '
                         f'Jazzy: source a Jazzy workspace, or use a shell without ROS sourced '
                         f'to get the project-local environment')
    if importlib.util.find_spec('rclpy') is None:
        return False
    missing = [m for m in RUNTIME_MODULES if importlib.util.find_spec(m) is None]
    if missing:
        raise SetupError(f'the sourced ROS 2 workspace lacks the Python modules '
                         f'{", ".join(missing)}; install them (versions in requirements.lock), '
                         f'or use a shell without ROS sourced to get the project-local '
                         f'environment')
    return True


def _set_up_local() -> None:
    """Make .venv and the overlay usable, building what is missing or stale.

    One set-up at a time: a second process waits for the first (a file lock in log/) and
    then finds the environment ready.
    """
    import fcntl
    LOG_DIR.mkdir(exist_ok=True)
    with open(LOG_DIR / 'setup.lock', 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        _set_up_locked()


def _set_up_locked() -> None:
    need_venv = not venv_is_complete()
    need_ifaces = need_venv or not STAMP.exists() or \
        STAMP.read_text().strip() != interfaces_digest()
    if not (need_venv or need_ifaces):
        return
    progress = _Progress()
    reason = ('new' if not VENV.exists() else
              'stale or incomplete, rebuilding' if need_venv else
              'ship_interfaces changed, rebuilding the interfaces')
    sys.stderr.write(f'ship-sil: setting up the environment in {VENV} ({reason}); '
                     f'log: {LOG}\n')
    with open(LOG, 'a') as log:
        log.write(f'\n==== set-up {time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())} '
                  f'({reason}) ====\n')
        try:
            if need_venv:
                # The marker goes last: a set-up that stops half-way is never reused.
                MARKER.unlink(missing_ok=True)
                build_venv(progress, log)
            build_interfaces(progress, log)
            if need_venv:
                MARKER.write_text(json.dumps(env_fingerprint()))
        except SetupError as exc:
            progress.done()
            log.write(f'ship-sil: {exc}\n')
            _fail(f'{exc}; log: {LOG}')
        except KeyboardInterrupt:
            progress.done()
            _fail('set-up interrupted; the next run starts it again')
    progress.done()
    sys.stderr.write(f'ship-sil: environment ready in {VENV} '
                     f'({time.monotonic() - progress.t0:.0f} s); log: {LOG}\n')


def _isolate(env: dict) -> None:
    """Keep discovery on this host unless the user chose otherwise."""
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def ensure() -> str:
    """Return the kind of environment this process runs in, re-executing into one first."""
    kind = os.environ.get(ENV_FLAG)
    if kind:
        return kind
    try:
        check_python()
        workspace = _sourced_workspace()
    except SetupError as exc:
        _fail(str(exc))
    if workspace:
        os.environ[ENV_FLAG] = 'workspace'
        _isolate(os.environ)
        # Packages the workspace has not built are used from this source tree, after it.
        src = [str(ROOT / p) for p in PYTHON_PACKAGES + EXAMPLE_PACKAGES]
        sys.path.extend(p for p in src if p not in sys.path)
        os.environ['PYTHONPATH'] = os.pathsep.join(
            [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p] + src)
        return 'workspace'
    _set_up_local()
    env = _runtime_env()
    env[ENV_FLAG] = 'local'
    _isolate(env)
    python = str(_venv_python())
    os.execve(python, [python, *sys.orig_argv[1:]], env)
    raise AssertionError('unreachable')  # pragma: no cover


if __name__ == '__main__':
    ensure()
    where = VENV if os.environ.get(ENV_FLAG) == 'local' else 'the sourced ROS 2 workspace'
    print(f'ship-sil: environment in {where}')
