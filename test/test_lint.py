"""Lint the project's Python as ament_flake8 and ament_pep257 would (settings in .flake8)."""

import subprocess
import sys

from conftest import ROOT

SOURCES = ['scripts', 'test', 'ship_core', 'ship_ros_common', 'ship_plant', 'ship_planner',
           'ship_controller', 'ship_sil',
           'ship_vessel_driver']


def test_flake8_with_ament_settings():
    proc = subprocess.run([sys.executable, '-m', 'flake8', '--config', str(ROOT / '.flake8'),
                           *SOURCES], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_flake8_plugins_are_active():
    proc = subprocess.run([sys.executable, '-m', 'flake8', '--version'],
                          capture_output=True, text=True, timeout=60)
    for plugin in ('flake8-docstrings', 'flake8-quotes', 'flake8-import-order',
                   'flake8-builtins', 'flake8-comprehensions'):
        assert plugin in proc.stdout.replace('_', '-'), proc.stdout
