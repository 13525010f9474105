"""The output-error refinement of a fitted hull (ship_sil.analysis.output_error).

Trials are sailed through the plant core against library vessels whose coefficients the fit
is not told; what is checked is the refined coefficients against the vessel file's, and the
held-out manoeuvres simulated with them against the recorded ones.
"""

from dataclasses import replace
import math

import numpy as np
import pytest
from ship_core.config import ConfigError
from ship_sil.analysis import identify as idf
from ship_sil.analysis import identify_report as report
from ship_sil.analysis import output_error as oe
from ship_sil.analysis import trial_runs as tr
from ship_sil.vessels import load_vessel


def test_from_a_start_20_percent_off_the_papers_ship_is_found_again():
    """Noise-free trials, every coefficient started 20 % off: the simulation pulls them back."""
    v = load_vessel('paper')
    names = ('speed steps', 'zigzag 10/10 port first')
    runs = tr.sail_set(v, names=names)
    recs = [runs[k][0] for k in names]
    fitted = idf.fit(recs, 'paper', window=1.0, span=4.0)
    start = replace(fitted, values={k: x * (1.2 if i % 2 else 0.8)
                                    for i, (k, x) in enumerate(fitted.values.items())},
                    current=(0.0, 0.0))
    refined = oe.refine(start, recs, v.length, window=1.0, step=0.2)
    assert refined.cost < 1e-3 * refined.cost_start
    for k in idf.PAPER:
        assert refined.values[k] == pytest.approx(getattr(v.hull, k), rel=5e-3), k
    assert math.hypot(*refined.current) < 1e-3
    assert refined.model.m11 == pytest.approx(refined.values['m11'])


def test_with_noise_it_predicts_the_held_out_turns_better_than_the_regression():
    """2 cm, 0.5 deg and 0.01 m/s of noise and an unknown 0.05 m/s current, the paper's ship.

    Measured on 2026-12-24: the regression's coefficients within 0.44 % and the held-out
    turning circles 1.31 and 1.01 deg RMS; refined, every coefficient within 0.5 %, the turns
    0.63 and 0.51 deg.
    """
    v = load_vessel('paper')
    kw = {'position_noise': 0.02, 'heading_noise': math.radians(0.5), 'velocity_noise': 0.01,
          'current': (0.05, math.radians(40.0))}
    refined = report.identify(v, output_error=True, step=0.1, **kw)
    before = report.validate_runs(refined.regression, refined.runs, refined.options['window'])
    assert refined.refined is not None and refined.refined.cost < refined.refined.cost_start
    for k, e in report.errors(refined).items():
        assert abs(e) < 0.02, (k, e)
    true_current = (0.05 * math.cos(math.radians(40.0)), 0.05 * math.sin(math.radians(40.0)))
    assert np.hypot(*np.subtract(refined.fit.current, true_current)) < 0.005
    for name in ('turn port', 'turn starboard'):
        after = refined.validation[name]['heading_rms']
        assert after < 1.0 and after < 0.7 * before[name]['heading_rms'], (name, before, after)
    zz = refined.validation['zigzag 20/20 starboard first']
    assert zz['heading_rms'] < 2.0 and zz['surge_rel'] < 0.03
    assert 'refined by output error' in report.table(refined)
    assert 'refined by output error' in report.vessel_data(refined)['source']['notes']


@pytest.mark.parametrize('kwargs, message', [
    ({'length': 0.0}, 'length: expected a positive hull length'),
    ({'length': 1.0, 'segment': 0.0}, 'segment and step: expected positive times'),
])
def test_bad_options_are_refused_in_one_line(kwargs, message):
    v = load_vessel('paper')
    rec = tr.sail(v, tr.standard_set(v)[1])[0]
    fitted = idf.fit([rec], 'paper', window=1.0, span=4.0)
    with pytest.raises(ConfigError, match=message):
        oe.refine(fitted, [rec], **kwargs)


def test_an_input_delay_is_found_from_the_commanded_wrench():
    """Actuators that make the command 0.1 s late (5 periods); the bag holds the command."""
    v = load_vessel('paper')
    v = replace(v, limits=replace(v.limits, delay=0.1))
    names = ('speed steps', 'zigzag 10/10 port first')
    runs = tr.sail_set(v, names=names, commanded=True)
    recs = [runs[k][0] for k in names]
    delay, fitted, costs = oe.fit_delay(recs, range(0, 9), v.length, 'paper', window=1.0,
                                        span=4.0, step=0.1)
    assert delay == 5 and set(costs) == set(range(0, 9))
    assert costs[5] < 0.1 * min(costs[d] for d in (3, 7))
    for k in idf.PAPER:
        assert fitted.values[k] == pytest.approx(getattr(v.hull, k), rel=1e-3), k
    undelayed = idf.fit(recs, 'paper', window=1.0, span=4.0)  # a lag booked as inertia
    assert max(abs(undelayed.values[k] / getattr(v.hull, k) - 1) for k in idf.PAPER) > 0.01


def test_a_delay_is_shifted_by_whole_periods_and_refused_outside_the_recording():
    v = load_vessel('paper')
    rec = tr.sail(v, tr.standard_set(v)[0])[0]
    moved = idf.delayed(rec, 3)
    assert np.array_equal(moved.tau_u[3:], rec.tau_u[:-3])
    assert np.all(moved.tau_u[:3] == rec.tau_u[0])
    with pytest.raises(ConfigError, match='delay: -1 periods is outside'):
        idf.delayed(rec, -1)
