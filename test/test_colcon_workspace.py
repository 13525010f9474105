"""The packages are real ament packages: colcon builds them, and the scripts use the result."""

import os
import subprocess
import sys

import _env
from conftest import ROOT
import pytest

pytestmark = pytest.mark.ros


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    base = tmp_path_factory.mktemp('ws')
    proc = subprocess.run([sys.executable, 'scripts/colcon_build.py', '--base', str(base)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return base / 'install'


def test_colcon_installs_every_package(workspace):
    index = workspace / 'share' / 'ament_index' / 'resource_index' / 'packages'
    for pkg in ('ship_interfaces', 'ship_plant', 'ship_planner', 'ship_controller', 'ship_sil',
                'ship_vessel_driver'):
        assert (index / pkg).exists(), pkg
        assert (workspace / 'share' / pkg / 'package.xml').exists(), pkg
    for pkg, exe in (('ship_plant', 'plant_node'), ('ship_planner', 'planner_node'),
                     ('ship_controller', 'controller_node'), ('ship_sil', 'recorder'),
                     ('ship_sil', 'smoke_talker'), ('ship_vessel_driver', 'nmea_driver'),
                     ('ship_vessel_driver', 'vessel_emulator')):
        assert (workspace / 'lib' / pkg / exe).exists(), (pkg, exe)
    site = workspace / 'lib' / f'python{sys.version_info[0]}.{sys.version_info[1]}' / \
        'site-packages'
    assert (site / 'ship_interfaces' / 'msg' / '_reference_state.py').exists()


def test_scripts_use_a_sourced_workspace(workspace):
    site = workspace / 'lib' / f'python{sys.version_info[0]}.{sys.version_info[1]}' / \
        'site-packages'
    env = {k: v for k, v in os.environ.items()
           if k not in (_env.ENV_FLAG, '_ROS_WHEELS_BOOTSTRAP_COMPLETE', 'ROS_DOMAIN_ID')}
    # What `source install/setup.sh` gives on top of the wheels (no overlay of .venv).
    env['AMENT_PREFIX_PATH'] = f'{workspace}{os.pathsep}{_env.VENV}'
    env['PYTHONPATH'] = str(site)
    env['LD_LIBRARY_PATH'] = str(workspace / 'lib')
    proc = subprocess.run([str(_env.VENV / 'bin' / 'python'), 'scripts/run_sil.py', '--smoke'],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'environment: workspace' in proc.stdout
    assert f'ship_interfaces from {site}' in proc.stdout
