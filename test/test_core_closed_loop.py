"""The paper's results, offline at 50 Hz with zero-order hold (pure core)."""

import numpy as np
import pytest
from ship_controller.backstepping import Gains
from ship_sil.analysis.tracking import settling_time
from ship_sil.run.closed_loop import simulate
from ship_sil.scenario import BUILTIN


@pytest.fixture(scope='module', params=[('paper', 'exact'), ('paper_drag', 'exact'),
                                        ('paper', 'printed'), ('paper_drag', 'printed')],
                ids=lambda p: '-'.join(p))
def run(request):
    name, derivative = request.param
    sc = BUILTIN[name]
    return simulate(sc.with_(gains=Gains(derivative=derivative)))


def test_run_covers_450_s_at_50_hz(run):
    assert len(run.t) == 22500 and run.t[1] == 0.02


def test_position_error_below_0_1_m_within_65_s(run):
    assert settling_time(run.t, run.position_error, 0.1) < 65.0


def test_heading_error_below_0_05_rad_within_2_s(run):
    assert settling_time(run.t, run.heading_error, 0.05) < 2.0


def test_commands_converge_to_the_feedforward(run):
    # After the transient the commands stay within 0.5 % of the feedforward's peak (21 N,
    # 19 N m); what remains is the controller correcting the zero-order hold near the
    # turning points of the sinusoid, where tau_rr changes fastest.
    late = run.t > 100.0
    assert np.abs(run.cmd[late, 0] - run.ref[late, 10]).max() < 0.05  # tau_u - tau_ur [N]
    assert np.abs(run.cmd[late, 1] - run.ref[late, 11]).max() < 0.1  # tau_r - tau_rr [N m]
    assert run.diag[-1, 6] < 1e-6  # V4 at the end
    assert run.diag[late, 6].max() < 1e-4


def test_settling_time_definition():
    t = np.arange(5.0)
    assert settling_time(t, np.array([3, 2, 0.5, 0.05, 0.01]), 0.1) == 3.0
    assert settling_time(t, np.array([3, 2, 0.5, 0.05, 0.2]), 0.1) == float('inf')
    assert settling_time(t, np.zeros(5), 0.1) == 0.0
