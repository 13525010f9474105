"""Open-loop vessel responses (scripts/vessel_responses.py): steps and turns, the figure."""

import subprocess
import sys

from conftest import ROOT
import numpy as np
import pytest
from scipy.optimize import fsolve
from ship_core.manoeuvring import hull_accelerations
from ship_sil.analysis import vessel_responses as vr
from ship_sil.vessels import load_vessel


@pytest.mark.parametrize('name', ['paper', 'cybership2', 'otter', 'kvlcc2'])
def test_speed_steps_settle_at_the_speeds_their_forces_hold(name):
    """Each step's force holds its speed (clipped by the limit): the end of each hold."""
    v = load_vessel(name)
    steps = vr.speed_steps(v)
    n = (len(steps['t']) - 1) // len(vr.STEP_FACTORS)
    for i, (factor, force) in enumerate(zip(vr.STEP_FACTORS, steps['forces'])):
        end = steps['state'][(i + 1) * n, 3]
        # the speed the force holds: D_u(u) = force, solved independently
        held = fsolve(lambda u: v.hull.damping(u[0], 0.0, 0.0)[0] - force, [factor])[0]
        assert end == pytest.approx(held, rel=2e-3), (name, i)
        assert steps['applied'][(i + 1) * n, 0] == pytest.approx(force, rel=1e-6)


@pytest.mark.parametrize('name', ['paper', 'otter', 'kvlcc2'])
def test_a_turning_circle_ends_in_the_hulls_steady_turn(name):
    """The last 30 s of a turn are the steady state of the hull under its force and moment."""
    v = load_vessel(name)
    for moment in vr.turn_moments(v):
        run = vr.turning(v, moment)
        st = vr.steady_turn(run)
        made_u, made_r, made_v = run['applied'][-1]  # through the thrusters: what they make
        u, vv, r = fsolve(lambda x: hull_accelerations(v.hull, *x, made_u, made_r, made_v),
                          run['state'][-1, 3:])
        assert st['yaw_rate'] == pytest.approx(r, rel=1e-3)
        assert st['speed'] == pytest.approx(np.hypot(u, vv), rel=1e-3)
        assert st['yaw_rate'] * moment > 0  # a port moment turns to port


def test_the_script_draws_a_figure_and_refuses_an_unknown_vessel(tmp_path):
    run = [sys.executable, 'scripts/vessel_responses.py', '--out', str(tmp_path)]
    proc = subprocess.run([*run, '--vessels', 'paper'], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    png = tmp_path / 'paper_responses.png'
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 20000
    assert 'steady yaw rate' in proc.stdout
    proc = subprocess.run([*run, '--vessels', 'titanic'], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1
    assert "'titanic' is not a vessel of the library" in proc.stderr
