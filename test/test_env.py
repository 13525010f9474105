"""The environment bootstrap of scripts/_env.py: checks, diagnosis, staleness detection."""

import json
import os
import shutil
import subprocess
import sys

import _env
from conftest import ROOT
import pytest


@pytest.mark.parametrize('version, ok', [((3, 9), False), ((3, 10), True), ((3, 11), True),
                                         ((3, 13), True), ((3, 14), False), ((2, 7), False)])
def test_python_version_check(version, ok):
    if ok:
        _env.check_python(version)
    else:
        with pytest.raises(_env.SetupError, match=r'not supported: ROS 2 Jazzy wheels exist'):
            _env.check_python(version)


@pytest.mark.parametrize('log, expected', [
    ('WARNING: Retrying ... Failed to establish a new connection: [Errno 101] Network is '
     'unreachable', 'cannot reach the Python package index'),
    ('ERROR: No matching distribution found for ros-jazzy-rclpy==7.1.6',
     'has no ros-jazzy-rclpy==7.1.6 for Python'),
    ('OSError: [Errno 28] No space left on device', 'no space left on device'),
    ('something else entirely', 'installing the pinned dependencies failed'),
])
def test_pip_failures_are_diagnosed(log, expected):
    assert expected in _env.diagnose_pip_failure(log)


def test_missing_compiler_is_named(tmp_path):
    env = {'PATH': str(tmp_path)}
    with pytest.raises(_env.SetupError, match=r'no C and no C\+\+ compiler.*build-essential'):
        orig = os.environ['PATH']
        try:
            os.environ['PATH'] = str(tmp_path)
            _env.find_compilers(env)
        finally:
            os.environ['PATH'] = orig


def test_marker_detects_incomplete_and_stale_environments(tmp_path):
    (tmp_path / 'bin').mkdir()
    (tmp_path / 'bin' / 'python').touch()
    marker = tmp_path / 'ship-env.json'
    assert not _env.venv_is_complete(marker)  # set-up stopped before writing the marker
    marker.write_text(json.dumps(_env.env_fingerprint()))
    assert _env.venv_is_complete(marker)
    stale = dict(_env.env_fingerprint(), lock='0' * 64)  # requirements.lock changed
    marker.write_text(json.dumps(stale))
    assert not _env.venv_is_complete(marker)
    marker.write_text('{half')
    assert not _env.venv_is_complete(marker)


def test_interface_digest_follows_msg_changes(tmp_path):
    src = tmp_path / 'ship_interfaces'
    shutil.copytree(ROOT / 'ship_interfaces', src)
    before = _env.interfaces_digest(src)
    assert _env.interfaces_digest(src) == before
    msg = src / 'msg' / 'ReferenceState.msg'
    msg.write_text(msg.read_text() + 'float64 extra  # [m]\n')
    assert _env.interfaces_digest(src) != before


def test_this_run_uses_a_complete_environment():
    kind = os.environ.get(_env.ENV_FLAG)
    assert kind in ('local', 'workspace')
    if kind == 'local':
        assert _env.venv_is_complete()
        assert _env.STAMP.read_text().strip() == _env.interfaces_digest()


def test_set_up_errors_are_one_line_without_traceback():
    code = ('import sys; sys.path.insert(0, "scripts"); import _env; '
            'sys.version_info = (3, 9, 0); _env.ensure()')
    env = {k: v for k, v in os.environ.items() if k != _env.ENV_FLAG}
    proc = subprocess.run([sys.executable, '-c', code], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'Traceback' not in proc.stderr
    assert proc.stderr.startswith('ship-sil: Python 3.9 is not supported')
