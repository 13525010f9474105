"""The robust law, chosen by a scenario (controller.law), runs in the SIL as offline.

Real processes over real DDS (run_sil.py, one process per node, lockstep), the bag read back
with mcap; the offline closed loop (no ROS) runs the same cores.
"""

import subprocess
import sys

from conftest import ROOT
import numpy as np
import pytest
from sil_helpers import read_mcap, run_sil

pytestmark = pytest.mark.ros

CROSS_CURRENT = '''base: paper
name: cross_current
duration: 120
controller: {law: robust}
disturbance: {current: {speed: 0.1, direction: 1.5708}}
'''


def test_the_robust_law_runs_in_the_sil_as_in_the_offline_loop(tmp_path):
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import load_scenario
    spec = tmp_path / 'cross_current.yaml'
    spec.write_text(CROSS_CURRENT)
    run_sil('--scenario', spec, '--out', tmp_path / 'bag')
    msgs = read_mcap(tmp_path / 'bag')
    scenario = load_scenario(str(spec))
    offline = simulate(scenario)
    odom = sorted(msgs['/ship/odom'], key=lambda x: x[0])
    xy = np.array([[m.pose.pose.position.x, m.pose.pose.position.y] for _, m, _ in odom])
    assert len(xy) == 6000
    assert np.abs(xy - offline.state[:, :2]).max() <= 1e-6
    # In a 0.1 m/s cross-current the robust law holds the path; the paper's law cannot
    # (offline 2026-12-21: 3.5 mm and 1.9 m over the last 10 s).
    assert offline.position_error[-500:].max() < 0.01
    paper = simulate(scenario.with_(controller=scenario.controller.__class__(law='paper')))
    assert paper.position_error[-500:].max() > 0.5


def test_an_unknown_law_is_refused_in_one_line(tmp_path):
    spec = tmp_path / 'bad.yaml'
    spec.write_text('base: paper\ncontroller: {law: pid}\n')
    proc = subprocess.run([sys.executable, 'scripts/run_sil.py', '--scenario', str(spec),
                           '--no-record'], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().count('\n') == 0 and 'controller.law' in proc.stderr, \
        proc.stderr
