"""The boat-side allocator node over real DDS: cmd_wrench in, per-thruster setpoints out."""

import math
import subprocess
import sys

from conftest import ROOT
import pytest
from sil_helpers import allocator_exchange

pytestmark = pytest.mark.ros


def test_the_allocator_node_sends_what_the_core_allocates_and_zero_on_the_way_out(tmp_path):
    from ship_core.allocation import AllocationConfig, Allocator
    from ship_sil.vessels import load_vessel
    otter = load_vessel('otter')
    core = Allocator(otter.thrusters, AllocationConfig())
    commands = [(100.0, 10.0), (300.0, 50.0), (-50.0, -20.0), (math.nan, 1.0)]
    got, code, log = allocator_exchange(commands, tmp_path, '-p', 'output:=thrust')
    assert len(got['achieved']) == 4, log
    for k, (tau_u, tau_r) in enumerate(commands):
        expected = core.allocate(*((tau_u, tau_r) if math.isfinite(tau_u) else (0.0, 0.0)))
        assert (got['port'][k], got['starboard'][k]) == pytest.approx(expected.thrusts)
        a = got['achieved'][k]
        assert a.header.stamp.sec == k and a.header.frame_id == 'base_link'
        assert (a.wrench.force.x, a.wrench.torque.z) == pytest.approx(
            (expected.surge, expected.yaw))
    # The SIL's plant allocates inside itself: the same setpoints as the node on the boat.
    from ship_plant.thruster_dynamics import SimulatedThrusters
    plant = SimulatedThrusters(otter.thrusters, otter.allocation, 0.02)
    for k, (tau_u, tau_r) in enumerate(commands[:3]):
        plant.step(tau_u, tau_r)
        assert (got['port'][k], got['starboard'][k]) == pytest.approx(plant.setpoints)
    assert got['achieved'][1].wrench.force.x < 300.0  # saturated: yaw first, surge cut
    assert got['achieved'][1].wrench.torque.z == pytest.approx(50.0)
    assert got['port'][-1] == 0.0 and got['starboard'][-1] == 0.0, log  # zero on the way out
    assert code == 130 and '1 refused' in log


def test_the_allocator_node_normalises_for_escs(tmp_path):
    from ship_core.allocation import AllocationConfig, Allocator
    from ship_sil.vessels import load_vessel
    t = load_vessel('otter').thrusters
    thrusts = Allocator(t, AllocationConfig()).allocate(100.0, 10.0).thrusts
    got, code, log = allocator_exchange([(100.0, 10.0), (1e4, 0.0)], tmp_path, '-p',
                                        'output:=normalised', suffix='command')
    assert len(got['achieved']) == 2, log
    for i, name in enumerate(('port', 'starboard')):
        assert got[name][0] == pytest.approx(math.sqrt(thrusts[i] / 0.01108) / 103.9)
        assert got[name][1] == pytest.approx(1.0)  # full ahead, saturated


def test_an_allocator_without_thrusters_is_refused_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'ship_allocator.allocator_node'],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2
    assert 'thrusters.names: no thrusters' in proc.stderr and 'Traceback' not in proc.stderr
