"""Identification from the thruster setpoints with the actuator model (actuator_wrench).

* the replay of the plant's setpoints (ship_sil.analysis.actuator_wrench.replay) makes the
  wrench the plant's thrusters made, to round-off: the Otter's two propellers (a zig-zag at
  the whole yaw-moment limit, which saturates them) and the KVLCC2 model's propeller with
  its rudder (its inflow from the recorded velocities);
* an Otter whose propellers lag by 0.5 s: the fit from the commanded wrench is far off, the
  fit from the setpoints through the actuator model recovers the hull;
* the setpoints of a trial bag held on its grid and replayed (setpoint_wrench), and its
  refusals: a vessel without thrusters, a bag without setpoints, another vessel's;
* through a real bag: a short SIL trial of that Otter with scripts/run_trial.py, then
  scripts/identify_model.py --wrench setpoints (and its one-line refusals).
"""

from pathlib import Path
import re
import subprocess
import sys

from conftest import ROOT
import numpy as np
import pytest
from ship_core.config import ConfigError
from ship_core.trials import Manoeuvre
from ship_plant.plant import Plant
from ship_sil import yaml_io
from ship_sil.analysis import actuator_wrench as aw
from ship_sil.analysis import identify as idf
from ship_sil.analysis import trial_runs as tr
from ship_sil.analysis.trial_bags import TrialBag
from ship_sil.vessels import load_vessel
from sil_helpers import fitted_coefficients, read_mcap

#: A short trial set of the Otter that never saturates its propellers: speed steps to 0.5
#: and 1 m/s, a zig-zag 10/10 (fitted) and a 20/20 to starboard (held out), 60 s at most.
OTTER_FORCES = (38.8, 77.6)  # [N]: the surge forces of 0.5 and 1 m/s
SHORT = f'''
safety: {{geofence_radius: 100.0, speed_max: 3.0, time_max: 200.0, odom_timeout: 0.5}}
manoeuvres:
  - {{kind: speed_steps, forces: [{OTTER_FORCES[0]}, {OTTER_FORCES[1]}], hold: 8.0}}
  - {{kind: zigzag, surge: {OTTER_FORCES[1]}, moment: 20.0, approach: 4.0, angle: 10.0,
     switches: 4, duration: 20.0}}
  - {{kind: zigzag, surge: {OTTER_FORCES[1]}, moment: -20.0, approach: 4.0, angle: 20.0,
     switches: 4, duration: 20.0}}
'''
FITTED = ('m11', 'm22', 'm33', 'd11', 'd22', 'd33', 'm23', 'n_rr')


class SetpointPlant(Plant):
    """The plant, keeping each period's thruster setpoints as thrusters/setpoint has them."""

    last = None  # the plant of the last sail

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.setpoints = []
        self.saturated = 0  # periods whose allocation saturated

    def step(self, tau_u, tau_r):
        out = super().step(tau_u, tau_r)
        self.saturated += out[2]
        sim = self.thrusters
        self.setpoints.append(list(sim.targets) +
                              [sim.angle_setpoints[i] for i in sim.thrusters.steered])
        SetpointPlant.last = self
        return out


def sail(monkeypatch, vessel, manoeuvre, commanded=False) -> tuple:
    """Return (Recording, setpoints (n, k)) of one manoeuvre sailed through the plant core."""
    monkeypatch.setattr(tr, 'Plant', SetpointPlant)
    rec, trial = tr.sail(vessel, manoeuvre, commanded=commanded)
    assert trial.reason == 'done'
    return rec, np.array(SetpointPlant.last.setpoints)


def lagged_otter(tmp_path: Path, time_constant: float = 0.5):
    """Return the Otter with propellers of this lag [s], written as a vessel file."""
    data = yaml_io.load((ROOT / 'vessels' / 'otter.yaml').read_text())
    data['name'] = 'otter_lagged'
    data['thrusters']['time_constant'] = [time_constant] * 2
    path = tmp_path / 'otter_lagged.yaml'
    path.write_text(yaml_io.dump(data, sort_keys=False))
    return path


def short_set() -> list:
    text = yaml_io.load(SHORT)
    return [Manoeuvre(**m) for m in text['manoeuvres']]


def script(name, *args, timeout=300):
    return subprocess.run([sys.executable, f'scripts/{name}', *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


# --- the replay against the plant ----------------------------------------------------------
@pytest.mark.parametrize('name', ['otter', 'kvlcc2'])
def test_the_replayed_setpoints_make_the_plants_wrench_to_round_off(name, monkeypatch):
    v = load_vessel(name)
    if name == 'otter':  # the standard zig-zag 20/20: its yaw moment saturates the propellers
        m = tr.standard_set(v)[3]
    else:  # a turn on the rudder, short: the model ship is slow
        m = Manoeuvre(kind='turn', surge=tr.vr.surge_force(v, v.typical_speed),
                      moment=tr.vr.turn_moments(v)[-1], approach=10.0, duration=40.0)
    rec, sp = sail(monkeypatch, v, m)
    if name == 'otter':
        assert SetpointPlant.last.saturated > 100
    k = v.thrusters.count
    made = aw.replay(v.thrusters, v.allocation, tr.PERIOD, sp[:, :k], sp[:, k:],
                     np.column_stack([rec.u, rec.v, rec.r]))
    plant = np.column_stack([rec.tau_u, rec.tau_v, rec.tau_r])
    scale = np.max(np.abs(plant), axis=0)
    assert np.all(scale[[0, 2]] > 10.0)  # a wrench that is not nothing
    if name == 'kvlcc2':
        assert scale[1] > 10.0  # the rudder's sway force
    np.testing.assert_allclose(made, plant, rtol=0.0, atol=1e-12 * scale.max())  # measured: 0


def test_replay_refuses_setpoints_that_do_not_fit_the_thrusters():
    v = load_vessel('kvlcc2')
    with pytest.raises(ConfigError, match='the vessel has 1 thrusters'):
        aw.replay(v.thrusters, v.allocation, 0.02, np.zeros((5, 2)))
    with pytest.raises(ConfigError, match='need their angle setpoints'):
        aw.replay(v.thrusters, v.allocation, 0.02, np.zeros((5, 1)))
    with pytest.raises(ConfigError, match='input setpoints are not all finite'):
        aw.replay(v.thrusters, v.allocation, 0.02, np.full((5, 1), np.nan), np.zeros((5, 1)),
                  np.zeros((5, 3)))


# --- the fit -------------------------------------------------------------------------------
def test_with_lagging_propellers_the_setpoints_recover_the_hull_and_the_commands_do_not(
        tmp_path, monkeypatch):
    v = load_vessel(str(lagged_otter(tmp_path)))
    fit_on, commanded, setpoints = ('speed steps', 'zigzag 10/10 port first'), {}, {}
    for m in short_set():
        rec, sp = sail(monkeypatch, v, m, commanded=True)
        assert SetpointPlant.last.saturated == 0
        made = aw.replay(v.thrusters, v.allocation, tr.PERIOD, sp)
        assert not np.allclose(made[:, 0], rec.tau_u, atol=1.0)  # the lag: 0.5 s
        commanded[m.name] = rec
        setpoints[m.name] = idf.Recording(rec.name, rec.t, rec.x, rec.y, rec.psi, rec.u,
                                          rec.v, rec.r, made[:, 0], made[:, 2], made[:, 1])
    names = idf.STRUCTURES['coupled'] + ('cd',)
    err, heading = {}, {}
    for label, recs in (('commands', commanded), ('setpoints', setpoints)):
        f = idf.fit([recs[n] for n in fit_on], names, window=1.0, span=4.0, iv=0,
                    current=True, cross_flow=v.hull.cross_flow)
        err[label] = {k: f.values[k] / getattr(v.hull, k) - 1.0 for k in FITTED}
        err[label]['cd'] = f.values['cd'] - 1.0
        held = recs['zigzag 20/20 starboard first']
        heading[label] = idf.compare(held, idf.simulate(f.model, held))['heading_rms']
    good, bad = err['setpoints'], err['commands']
    # measured: m11 0.002 %, d11 0.006 %; m22, d22, m23, m33, d33, n_rr 0.1-1.5 %; cd 5 %
    # (with the velocities from the odometry: d11 0.1 %, the others up to 1.3 %, cd 0.1 %)
    assert abs(good['m11']) < 1e-3 and abs(good['d11']) < 5e-3, good
    for k in ('m22', 'd22', 'm23', 'm33', 'd33', 'n_rr'):
        assert abs(good[k]) < 0.03, (k, good[k])
    assert abs(good['cd']) < 0.15
    # measured: m11 +22 %, m22 +148 %, m33 +179 %, d22 +179 %, d33 -263 %
    assert bad['m11'] > 0.1 and bad['m22'] > 1.0 and bad['m33'] > 1.0
    assert max(abs(e) for e in bad.values()) > 30 * max(abs(e) for e in good.values())
    # the held-out zig-zag: measured 3.8 deg heading RMS against 0.012 deg
    assert heading['commands'] > 1.0 and heading['setpoints'] < 0.1


# --- a trial bag's setpoints ---------------------------------------------------------------
def trial_bag(rec, setpoints, names, period=tr.PERIOD) -> TrialBag:
    state = np.column_stack([rec.x, rec.y, rec.psi, rec.u, rec.v, rec.r])
    tau = np.column_stack([rec.tau_u, rec.tau_r])
    return TrialBag(Path('b'), rec.t - rec.t[0], state, tau, [], period, False, 0,
                    setpoints=setpoints, setpoint_names=tuple(names))


def test_a_trial_bags_setpoints_make_the_wrench_and_wrong_ones_are_refused(monkeypatch):
    v = load_vessel('kvlcc2')
    m = Manoeuvre(kind='turn', surge=tr.vr.surge_force(v, v.typical_speed),
                  moment=tr.vr.turn_moments(v)[-1], approach=2.0, duration=20.0)
    rec, sp = sail(monkeypatch, v, m)
    assert aw.entry_names(v.thrusters) == ['main', 'main/angle']
    tb = aw.setpoint_wrench(trial_bag(rec, sp, ['main', 'main/angle']), v)
    np.testing.assert_allclose(tb.tau, np.column_stack([rec.tau_u, rec.tau_r, rec.tau_v]),
                               rtol=0.0, atol=1e-9)
    # before the first setpoint (NaN: none yet) the thrusters are told to stay at rest
    late = sp.copy()
    late[:50] = np.nan
    tb = aw.setpoint_wrench(trial_bag(rec, late, ['main', 'main/angle']), v)
    assert np.all(tb.tau[:50] == 0.0) and np.all(tb.tau[50:, 0] > 0.0)
    for vessel, bag, said in (
            (load_vessel('paper'), trial_bag(rec, sp, ['main', 'main/angle']),
             'the vessel paper has no thrusters'),
            (v, trial_bag(rec, None, []), 'has no thruster setpoints (thrusters/setpoint)'),
            (v, trial_bag(rec, sp, ['port', 'port/angle']),
             'has the setpoints of port, port/angle; the vessel kvlcc2 has main, '
             'main/angle')):
        with pytest.raises(ConfigError, match=re.escape(said)):
            aw.setpoint_wrench(bag, vessel)


# --- through a real bag --------------------------------------------------------------------
@pytest.fixture(scope='module')
def otter_bag(tmp_path_factory):
    """Return (bag, vessel file) of the short trial set against the lagging Otter (SIL)."""
    tmp = tmp_path_factory.mktemp('setpoints')
    vessel = lagged_otter(tmp)
    (tmp / 'trials.yaml').write_text(SHORT)
    proc = script('run_trial.py', '--vessel', vessel, '--trial-set', tmp / 'trials.yaml',
                  '--out', tmp / 'bag', timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return tmp / 'bag', vessel


@pytest.mark.ros
def test_identify_model_fits_a_bags_setpoints_through_the_actuator_model(otter_bag, tmp_path):
    bag, vessel_file = otter_bag
    true = load_vessel(str(vessel_file)).hull
    errors, heading = {}, {}
    for wrench in ('setpoints', 'commands'):
        out = tmp_path / f'{wrench}.yaml'
        proc = script('identify_model.py', bag, '--wrench', wrench, '--vessel', vessel_file,
                      '--window', 1, '--span', 4, '--iv', 0, '--out', out, timeout=300)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        values = fitted_coefficients(proc.stdout, FITTED)
        errors[wrench] = {k: abs(values[k] / getattr(true, k) - 1.0) for k in FITTED}
        line = next(x for x in proc.stdout.splitlines() if 'zigzag 20/20 starboard first' in x
                    and 'heading RMS' in x)
        heading[wrench] = float(line.split('heading RMS')[1].split()[0])
        said = aw.WRENCHES[wrench] + (' of otter_lagged' if wrench == 'setpoints' else '')
        summary = proc.stdout.splitlines()[0]
        assert f'the wrench from {said}' in summary, summary
        notes = load_vessel(str(out)).source.notes
        assert f'(the wrench from {said})' in ' '.join(notes.split()), notes
    # measured: m11 0.01 %, d11 0.04 %, the others 0.1-0.9 %; the held-out zig-zag's
    # heading RMS 0.004 deg (with the velocities from the odometry: m11 0.02 %, d11 0.1 %,
    # the others up to 1.1 %, 0.012 deg). From the commands: m11 +18 %, m33 +181 %, 4.4 deg.
    good, bad = errors['setpoints'], errors['commands']
    assert good['m11'] < 1e-3 and good['d11'] < 5e-3, good
    assert max(good.values()) < 0.03, good
    assert bad['m11'] > 0.1 and max(bad.values()) > 1.0, bad
    assert heading['setpoints'] < 0.1 and heading['commands'] > 1.0, heading


@pytest.mark.ros
def test_identify_model_refuses_setpoints_it_cannot_use_in_one_line(otter_bag, tmp_path):
    bag, vessel_file = otter_bag
    from ship_sil.bags.mcap_io import bag_metadata, BagWriter
    bare = tmp_path / 'bare'  # the bag without its thruster topics
    writer = BagWriter(bare, bag_metadata(bag))
    msgs = read_mcap(bag)
    for topic, tp in (('/ship/odom', 'nav_msgs/msg/Odometry'),
                      ('/ship/cmd_wrench', 'geometry_msgs/msg/WrenchStamped'),
                      ('/ship/trial/phase', 'diagnostic_msgs/msg/DiagnosticArray')):
        cid = writer.add_topic(topic, tp, [])
        for i, (log_ns, _, raw) in enumerate(msgs[topic]):
            writer.write(cid, raw, log_ns, log_ns, i)
    writer.close()
    out = tmp_path / 'x.yaml'
    for args, said in (
            ((bare, '--vessel', vessel_file), f'--wrench setpoints: {bare} has no thruster '
                                              f'setpoints (thrusters/setpoint); use --wrench '
                                              f'commands'),
            ((bag, '--vessel', 'paper'), '--wrench setpoints: the vessel paper has no '
                                         'thrusters'),
            ((bag, '--vessel', 'kvlcc2'), 'has the setpoints of port, starboard; the vessel '
                                          'kvlcc2 has main, main/angle'),
            ((bag, '--wrench', 'thrusts'), "--wrench: invalid choice: 'thrusts'")):
        wrench = () if '--wrench' in args else ('--wrench', 'setpoints')
        proc = script('identify_model.py', *args, *wrench, '--out', out, timeout=60)
        assert proc.returncode == 2 and proc.stderr.count('\n') == 1, (args, proc.stderr)
        assert proc.stderr.startswith('identify_model.py: ') and said in proc.stderr, \
            (args, proc.stderr)
        assert 'Traceback' not in proc.stderr
    assert not out.exists()
