"""Identification of a hull from open-loop trials (ship_sil.analysis.identify, identify_vessel.py).

Trials are sailed through the plant core against library vessels whose coefficients the fit
is not told; what is checked is the fitted coefficients against the vessel file's and the
held-out manoeuvres simulated with the fitted model against the recorded ones.
"""

import math
import subprocess
import sys

from conftest import ROOT
import numpy as np
import pytest
from ship_core.config import ConfigError
from ship_sil.analysis import identify as idf
from ship_sil.analysis import identify_report as report
from ship_sil.analysis import trial_runs as tr
from ship_sil.vessels import load_vessel


@pytest.fixture(scope='module')
def paper():
    return report.identify(load_vessel('paper'), window=1.0, span=4.0, iv=0)


def test_the_trial_set_runs_every_manoeuvre_to_its_end_with_its_phases(paper):
    v = load_vessel('paper')
    rec, trial = tr.sail(v, tr.standard_set(v)[3])  # zigzag 20/20 to port first
    assert trial.reason == 'done' and not trial.aborted
    phases = trial.phases(0)
    assert [p.phase for p in phases] == ['approach', 'zig', 'zag', 'zig', 'zag', 'zig', 'zag']
    # each switch where the heading has passed 20 deg from the base course (the approach's)
    base = rec.psi[np.searchsorted(rec.t, phases[1].start)]
    switches = trial.switch_times[0]
    assert len(switches) == 6 and switches[-1] == pytest.approx(rec.t[-1] + tr.PERIOD)
    for i, t in enumerate(switches[:-1]):  # the last ends the trial: no sample after it
        k = np.searchsorted(rec.t, t)  # the sample the switch was made on
        assert rec.t[k] == t
        side = 1.0 if i % 2 == 0 else -1.0
        assert side * math.degrees(rec.psi[k] - base) >= 20.0
        assert side * math.degrees(rec.psi[k - 1] - base) < 20.0
    # the wrench made: the approach's surge force, then +-the whole yaw moment
    assert set(np.round(rec.tau_r, 9)) == {0.0, 10.0, -10.0}


def test_the_papers_ship_is_recovered_within_2_percent_from_noise_free_trials(paper):
    err = report.errors(paper)
    assert set(err) == set(idf.PAPER)
    for k, e in err.items():
        assert abs(e) < 0.02, (k, e)
        assert abs(e) < 1e-3, (k, e)  # measured: 0.0003 at most
    assert np.hypot(*paper.fit.current) < 1e-4  # no current, and none is found
    assert paper.fit.not_identifiable() == []
    for name, e in paper.validation.items():  # the held-out manoeuvres
        assert e['heading_rms'] < 0.05 and e['surge_rel'] < 1e-3, (name, e)


def test_cybership2_is_recovered_in_its_nonlinear_structure():
    r = report.identify(load_vessel('cybership2'), window=1.0, span=4.0, iv=0)
    err = report.errors(r)
    assert r.options['structure'] == 'nonlinear' and len(err) == 19
    # measured: the surge line and the masses within 0.1 %, the others 0.03-4.2 % but
    # n_rv (30 %), whose effect the trials hardly show
    for k in ('m11', 'm22', 'm33', 'd11', 'm23', 'x_uu', 'x_uuu', 'y_vv', 'n_vr'):
        assert abs(err[k]) < 0.002, (k, err[k])
    for k in ('d22', 'd33', 'd23', 'd32', 'n_rr', 'y_rv', 'y_vr', 'y_rr', 'n_vv'):
        assert abs(err[k]) < 0.05, (k, err[k])
    assert abs(err['n_rv']) < 0.5
    for name, e in r.validation.items():  # measured: 0.02-0.2 deg, surge below 0.1 %
        assert e['heading_rms'] < 0.5 and e['surge_rel'] < 0.005, (name, e)


def test_the_otter_is_identified_with_its_cross_flow_drag():
    r = report.identify(load_vessel('otter'), window=1.0, span=4.0, iv=0)
    assert r.options['structure'] == 'coupled' and 'cd' in r.fit.names
    err = report.errors(r)
    for k in ('m11', 'd11'):
        assert abs(err[k]) < 1e-3, (k, err[k])
    for k in ('m22', 'd22', 'm23', 'n_rr', 'cd'):  # measured 0.2-1.4 %
        assert abs(err[k]) < 0.03, (k, err[k])
    for k in ('m33', 'd33'):  # measured 5.3 %, 2.7 %: correlated with cd and n_rr
        assert abs(err[k]) < 0.1, (k, err[k])
    bad = dict(r.fit.not_identifiable())
    assert 'cd' in bad and 'd33' in bad  # the cross-flow drag against the yaw damping
    # which trial would separate them: measured, the pull-out (its yaw rate decays through
    # every rate the zig-zags' single speed does not), each VIF from 1e10-1e11 to below 1e6
    assert set(r.advice) == set(bad)
    for k in ('cd', 'd33', 'm33', 'n_rr'):
        name, vif_now, vif_then, _, _ = r.advice[k]
        assert name == 'pullout port' and vif_now > 1e9 and vif_then < 1e6, (k, r.advice[k])
    assert 'adding pullout port to the fit would bring its VIF from' in report.table(r)
    v = r.validation
    assert v['zigzag 20/20 starboard first']['heading_rms'] < 0.5  # measured 0.28 deg
    assert v['turn port']['heading_rms'] < 1.0  # measured 0.69 deg
    assert v['pullout port']['heading_rms'] < 5.0  # measured 2.2 deg


def test_with_noise_and_an_unknown_current_the_papers_ship_within_5_percent():
    """2 cm position noise, 0.5 deg heading noise, 0.01 m/s velocity noise, 0.05 m/s current."""
    r = report.identify(load_vessel('paper'), position_noise=0.02,
                        heading_noise=math.radians(0.5), velocity_noise=0.01,
                        current=(0.05, math.radians(40.0)), window=2.0, span=8.0, iv=3)
    err = report.errors(r)
    for k, e in err.items():  # measured: 0.2-0.6 %, d22 2.7 %
        assert abs(e) < 0.05, (k, e)
    assert np.hypot(r.fit.current[0] - r.current[0], r.fit.current[1] - r.current[1]) < 0.005
    zz = r.validation['zigzag 20/20 starboard first']
    assert zz['heading_rms'] < 2.0 and zz['surge_mean_rel'] < 0.03, zz  # measured 0.67 deg
    for name, e in r.validation.items():  # the turns: measured 5.6 deg RMS over 180 s
        assert e['heading_rms'] < 10.0 and e['surge_mean_rel'] < 0.03, (name, e)


def test_least_squares_alone_is_biased_by_the_noise_the_instruments_remove():
    v = load_vessel('paper')
    noise = tr.Noise(0.02, math.radians(0.5), 0.01, 0.01)
    runs = tr.sail_set(v, noise, names=tr.FIT_SET)
    recs = [runs[k][0] for k in tr.FIT_SET]
    ls = idf.fit(recs, 'paper', window=2.0, span=8.0, iv=0)
    iv = idf.fit(recs, 'paper', window=2.0, span=8.0, iv=3)
    assert ls.values['m22'] < 0.95 * 250.0  # measured: 9-12 % low
    assert abs(iv.values['m22'] / 250.0 - 1.0) < 0.02


def test_the_equations_at_the_samples_recover_the_papers_ship_without_noise():
    v = load_vessel('paper')
    runs = tr.sail_set(v, names=tr.FIT_SET)
    f = idf.fit([runs[k][0] for k in tr.FIT_SET], 'paper', window=0.3, span=None)
    for k in idf.PAPER:  # measured: 0.07 % at most (the filter's bias on the rates)
        assert f.values[k] == pytest.approx(getattr(v.hull, k), rel=2e-3), k


@pytest.mark.parametrize('kwargs, message', [
    ({'structure': ('m11', 'warp')}, 'warp: not coefficients of the model'),
    ({'structure': ('m11', 'cd')}, 'cd needs the cross-flow geometry'),
    ({'window': 0.05}, 'window: 0.05 s is 3 samples'),
    ({'span': -1.0}, 'span: expected a positive number'),
])
def test_bad_fit_options_are_refused_in_one_line(kwargs, message):
    v = load_vessel('paper')
    rec, _ = tr.sail(v, tr.standard_set(v)[1])
    with pytest.raises(ConfigError, match=message) as exc:
        idf.fit([rec], **kwargs)
    assert '\n' not in str(exc.value)


def test_a_recording_must_be_uniform():
    t = np.array([0.0, 0.1, 0.25, 0.3])
    z = np.zeros(4)
    with pytest.raises(ConfigError, match='not uniform in time'):
        idf.Recording('r', t, z, z, z, z, z, z, z, z)


def test_the_script_writes_a_vessel_file_that_runs_in_a_scenario(tmp_path):
    out = tmp_path / 'paper_fit.yaml'
    proc = subprocess.run([sys.executable, 'scripts/identify_vessel.py', '--vessel', 'paper',
                           '--out', str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert 'm22' in proc.stdout and 'validation on held-out manoeuvres' in proc.stdout
    vessel = load_vessel(str(out))
    assert vessel.name == 'paper_identified'
    assert 'Identified' in vessel.source.notes and 'zigzag 10/10' in vessel.source.notes
    true = load_vessel('paper').hull
    for k in idf.PAPER:
        assert getattr(vessel.hull, k) == pytest.approx(getattr(true, k), rel=1e-3)
    from ship_sil.run.closed_loop import simulate
    from ship_sil.scenario import scenario_from_dict
    s = scenario_from_dict({'base': 'paper', 'vessel': str(out), 'duration': 120.0})
    run = simulate(s)
    assert run.position_error[-1] < 0.05  # the paper's scenario converges as on the truth


@pytest.mark.parametrize('args, message', [
    (['--vessel', 'titanic'], "'titanic' is not a vessel of the library"),
    (['--position-noise', '-1'], 'expected a finite number >= 0'),
    (['--current', 'fast'], 'expected SPEED,DIRECTION'),
    (['--structure', 'cubic'], "invalid choice: 'cubic'"),
    (['--out', 'x.txt'], 'expected a .yaml file'),
    (['--bogus'], 'unrecognized arguments: --bogus'),
])
def test_bad_options_are_one_line(args, message):
    proc = subprocess.run([sys.executable, 'scripts/identify_vessel.py', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr
    assert message in proc.stderr and 'Traceback' not in proc.stderr


def test_a_diverging_simulation_is_nan_from_where_it_diverges_and_said():
    v = load_vessel('paper')
    rec, _ = tr.sail(v, tr.standard_set(v)[1])
    rec.tau_r[100:] = 1e200  # no hull holds this
    sim = idf.simulate(v.hull, rec)
    assert np.all(np.isfinite(sim[:100])) and np.all(np.isnan(sim[-10:]))
    assert idf.compare(rec, sim)['diverged']
    assert not idf.compare(rec, idf.simulate(v.hull, tr.sail(v, tr.standard_set(v)[1])[0]))[
        'diverged']


def test_a_closed_loop_run_recorded_in_a_bag_identifies_the_plants_hull(short_bag):
    """10 s of the paper's scenario through the SIL over DDS: odometry and commands alone."""
    (rec,) = idf.recordings_from_bags([short_bag])
    assert len(rec.t) == 500 and rec.period == pytest.approx(0.02)
    f = idf.fit([rec], 'paper', window=1.0, span=4.0, current=False)
    true = load_vessel('paper').hull
    for k in idf.PAPER:  # measured offline on the same 10 s: 0.14 % at most (m33)
        assert f.values[k] == pytest.approx(getattr(true, k), rel=0.005), k


def test_a_run_whose_steps_are_not_uniform_is_refused():
    from ship_sil.analysis.metrics import Run
    t = np.array([0.0, 0.02, 0.04, 0.07, 0.09])
    run = Run('b', {}, t, np.zeros((5, 6)), np.zeros((5, 8)), np.zeros((5, 2)),
              np.zeros((5, 8)), {})
    with pytest.raises(ConfigError, match='not uniform in time'):
        idf.recording_of_run(run)
