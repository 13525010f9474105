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
    # measured: the surge line and the masses within 0.1 %, the others 0.1-3.8 % but
    # d32 (5.8 %, of a small term) and n_rv (7.4 %), whose effects the trials hardly show
    for k in ('m11', 'm22', 'm33', 'd11', 'm23', 'x_uu', 'x_uuu', 'y_vv'):
        assert abs(err[k]) < 0.002, (k, err[k])
    for k in ('d22', 'd33', 'd23', 'n_rr', 'y_rv', 'y_vr', 'y_rr', 'n_vv', 'n_vr'):
        assert abs(err[k]) < 0.05, (k, err[k])
    for k in ('d32', 'n_rv'):
        assert abs(err[k]) < 0.15, (k, err[k])
    assert r.fit.not_identifiable() == []
    for name, e in r.validation.items():  # measured: 0.015-0.016 deg, surge below 0.2 %
        assert e['heading_rms'] < 0.1 and e['surge_rel'] < 0.005, (name, e)


def test_the_otter_is_identified_with_its_cross_flow_drag():
    r = report.identify(load_vessel('otter'), window=1.0, span=4.0, iv=0)
    assert r.options['structure'] == 'coupled' and 'cd' in r.fit.names
    err = report.errors(r)
    for k in ('m11', 'm22', 'd11', 'd22', 'm23'):  # measured 0.00-0.44 %
        assert abs(err[k]) < 0.01, (k, err[k])
    for k in ('m33', 'n_rr', 'cd'):  # measured 3.9 %, 1.9 %, 3.4 %
        assert abs(err[k]) < 0.06, (k, err[k])
    assert abs(err['d33']) < 0.2  # measured 10.4 %: against n_rr and cd (VIF 1e4)
    bad = dict(r.fit.not_identifiable())
    # the small terms the Otter does not have (0 in its file) are not determined
    assert set(bad) <= {'d23', 'd32', 'x_uu', 'y_vv'} and 'y_vv' in bad, bad
    assert set(r.advice) == set(bad)
    assert 'which trial would pin them down' in report.table(r)
    v = r.validation
    assert v['zigzag 20/20 starboard first']['heading_rms'] < 0.5  # measured 0.17 deg
    for name in ('turn port', 'turn starboard'):  # measured 1.53 deg over 180 s
        assert v[name]['heading_rms'] < 3.0, (name, v[name])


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


def test_with_noise_the_otter_is_identified_from_its_odometry_velocities_not_its_pose():
    """The Otter (yaw time constant 1 s) with 2 cm, 0.5 deg, 0.01 m/s of noise and a current.

    Its velocities differentiated from the noisy pose leave no valid hull with the default
    filter, and a hull that turns wrong with a longer one; the velocities its odometry
    carries give a model that predicts the held-out zig-zag and turn.
    """
    v = load_vessel('otter')
    noise = tr.Noise(0.02, math.radians(0.5), 0.01, 0.01 / v.length)
    names = tr.FIT_SET + ('zigzag 20/20 starboard first', 'turn port')
    runs = tr.sail_set(v, noise, (0.05, math.radians(40.0)), names=names)
    recs = [runs[k][0] for k in tr.FIT_SET]
    structure = idf.COUPLED + ('cd',)
    f = idf.fit(recs, structure, span=2.0, iv=3, cross_flow=v.hull.cross_flow)
    assert f.velocities == 'odometry' and f.iv_done == 3
    # measured: m33 -1.25 %, d33 -1.1 %, the rest within 0.4 % (cd 0.997 for 1)
    for k in ('m11', 'm22', 'm33', 'd11', 'd22', 'd33', 'm23', 'n_rr'):
        assert f.values[k] == pytest.approx(getattr(v.hull, k), rel=0.03), k
    assert f.values['cd'] == pytest.approx(1.0, rel=0.03)

    def validated(fitted, name):
        rec, trial = runs[name]
        after = [p for p in trial.phases(0) if p.phase != 'approach'][0].start
        return report.validate(fitted, rec, after, 1.0).errors
    e = validated(f, 'zigzag 20/20 starboard first')
    assert e['heading_rms'] < 2.0 and e['surge_mean_rel'] < 0.03, e  # measured 0.50 deg, 0.07 %
    turn = validated(f, 'turn port')['heading_rms']
    assert turn < 2.5  # measured 1.3 deg over 180 s of turning
    with pytest.raises(idf.FitError, match='not a valid hull'):  # measured: cd 14.4
        idf.fit(recs, structure, span=2.0, iv=3, cross_flow=v.hull.cross_flow,
                velocities='pose')
    # (with a 2 s filter and an 8 s span the pose gives a hull whose turn is 7.9 deg off:
    # docs/identification.md; not repeated here for the suite's time)


def test_odometry_without_velocities_is_refused_and_fitted_from_the_pose():
    v = load_vessel('paper')
    rec, _ = tr.sail(v, tr.standard_set(v)[1])
    z = np.zeros_like(rec.t)
    bare = idf.Recording('bare', rec.t, rec.x, rec.y, rec.psi, z, z, z, rec.tau_u, rec.tau_r)
    with pytest.raises(ConfigError, match='bare: the odometry carries no velocities') as exc:
        idf.fit([bare], 'paper')
    assert 'velocities pose' in str(exc.value) and '\n' not in str(exc.value)
    f = idf.fit([bare], 'paper', span=4.0, velocities='pose')
    assert f.velocities == 'pose'
    for k in idf.PAPER:  # measured: 0.003 % at most
        assert f.values[k] == pytest.approx(getattr(v.hull, k), rel=1e-3), k
    with pytest.raises(ConfigError, match='velocities: expected one of odometry, pose'):
        idf.fit([rec], 'paper', velocities='gps')


def test_the_intervals_hold_the_spread_the_filtered_samples_correlation_gives(monkeypatch):
    """Six seeds of noisy trials: each coefficient's spread against its standard error.

    Neighbouring equations share the filter's and the integral's samples; taken as
    independent, the standard errors are several times smaller than the spread the fits
    really have (measured on 2026-12-24: 1.6 to 9.6 times); by batch means, 0.42 to 2.7
    times (d11 the widest: the current's own uncertainty is not in it).
    """
    v = load_vessel('paper')
    names = ('speed steps', 'zigzag 10/10 port first', 'zigzag 20/20 port first')
    noise = tr.Noise(0.02, math.radians(0.5), 0.01, 0.01 / v.length)
    sails = [tr.sail_set(v, noise, (0.05, math.radians(40.0)), seed=s, names=names)
             for s in range(6)]

    def ratios():
        fits = [idf.fit([r[k][0] for k in names], 'paper', span=2.0, iv=3) for r in sails]
        vals = np.array([[f.values[k] for k in idf.PAPER] for f in fits])
        se = np.array([[f.stderr[k] for k in idf.PAPER] for f in fits])
        return dict(zip(idf.PAPER, vals.std(axis=0, ddof=1) / se.mean(axis=0)))
    blocked = ratios()
    batch_means = idf._batch_means
    monkeypatch.setattr(idf, '_batch_means', lambda g, lengths, block: batch_means(
        g, lengths, 1))
    independent = ratios()
    for k in idf.PAPER:
        assert 0.3 < blocked[k] < 4.0, (k, blocked[k])
        assert independent[k] > 1.3 * blocked[k], (k, independent[k], blocked[k])
    assert max(independent.values()) > 4.0


def test_least_squares_alone_is_biased_by_the_noise_the_instruments_remove():
    v = load_vessel('paper')
    noise = tr.Noise(0.02, math.radians(0.5), 0.01, 0.01)
    names = ('speed steps', 'zigzag 10/10 port first', 'zigzag 10/10 starboard first',
             'zigzag 20/20 port first')
    runs = tr.sail_set(v, noise, names=names)
    recs = [runs[k][0] for k in names]
    ls = idf.fit(recs, 'paper', window=2.0, span=8.0, iv=0, velocities='pose')
    iv = idf.fit(recs, 'paper', window=2.0, span=8.0, iv=3, velocities='pose')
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
    true = load_vessel('paper').hull
    f = idf.fit([rec], 'paper', window=1.0, span=4.0, current=False, velocities='pose')
    for k in idf.PAPER:  # measured: 0.14 % at most (m33)
        assert f.values[k] == pytest.approx(getattr(true, k), rel=0.005), k
    f = idf.fit([rec], 'paper', window=1.0, span=4.0, current=False)  # the odometry's twist
    for k in idf.PAPER:  # measured: 1.2 % at most (m33, of 88 equations after the start)
        assert f.values[k] == pytest.approx(getattr(true, k), rel=0.025), k


def test_a_run_whose_steps_are_not_uniform_is_refused():
    from ship_sil.analysis.metrics import Run
    t = np.array([0.0, 0.02, 0.04, 0.07, 0.09])
    run = Run('b', {}, t, np.zeros((5, 6)), np.zeros((5, 8)), np.zeros((5, 2)),
              np.zeros((5, 8)), {})
    with pytest.raises(ConfigError, match='not uniform in time'):
        idf.recording_of_run(run)
