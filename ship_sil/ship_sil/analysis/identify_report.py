"""Identify a library vessel from its SIL trials: the fit, its validation, a table, a file.

What ``scripts/identify_vessel.py`` runs: the standard trial set of
:mod:`ship_sil.analysis.trial_runs` against the vessel (with odometry noise and an unknown
current if asked), :func:`ship_sil.analysis.identify.fit` on :data:`trial_runs.FIT_SET`,
the held-out manoeuvres simulated with the fitted model and compared
(:func:`ship_sil.analysis.identify.compare`), and the fitted model written as a vessel file.
"""

from dataclasses import dataclass, fields
import math
from pathlib import Path

from ship_core.manoeuvring import ManoeuvringModel
from ship_sil.analysis import identify as idf
from ship_sil.analysis import output_error as oe
from ship_sil.analysis import trial_runs as tr


@dataclass
class Result:
    """An identification of a vessel: the fit, the truth, the validation."""

    vessel: object
    fit: idf.Fit
    truth: dict  # name -> true value of each fitted coefficient
    current: tuple  # the true (Vx, Vy) [m/s]
    validation: dict  # held-out manoeuvre name -> identify.compare errors
    options: dict
    refined: oe.Refined = None  # the output-error refinement (None: the regression alone)
    regression: idf.Fit = None  # with a refinement: the regression it started from
    runs: dict = None  # the trials sailed: {name: (Recording, Trial)}
    advice: dict = None  # identify.advise: the held-out manoeuvre that would pin each down


def _true(vessel, name: str) -> float:
    return vessel.hull.cross_flow.cd if name == 'cd' else float(getattr(vessel.hull, name))


def default_structure(vessel) -> str:
    """Return the structure fitted by default: paper, nonlinear, or coupled with cross-flow.

    With a cross-flow geometry the nonlinear terms are left out: the cross-flow drag is
    nearly a combination of them, and together they are not identifiable.
    """
    if vessel.hull.is_paper_form:
        return 'paper'
    return 'coupled' if vessel.hull.cross_flow.active else 'nonlinear'


def identify(vessel, structure=None, position_noise=0.0, heading_noise=0.0,
             velocity_noise=0.0, current=(0.0, 0.0), window=1.0, span=2.0, iv=3,
             seed=0, cross_flow=True, output_error=False, segment=30.0,
             step=None, velocities='odometry') -> Result:
    """Sail the trial set, fit on the fit set, validate on the rest; return a Result.

    heading_noise [rad]; current (speed [m/s], direction [rad]); span None: the equations at
    the samples. The yaw-rate noise is velocity_noise over the vessel's length. cross_flow:
    fit the cross-flow drag coefficient of a hull that has one (False: leave it to the
    quadratic terms, the model fitted has none). output_error: refine the regression by
    output error (:func:`ship_sil.analysis.output_error.refine`) on the same fit set, in
    segments of ``segment`` s simulated at ``step`` s (default: a 40th of the time the
    vessel takes to sail its length at its typical speed, at least one period). velocities:
    'odometry' (the recorded velocities, the default) or 'pose' (the pose differentiated).
    """
    cross = vessel.hull.cross_flow if vessel.hull.cross_flow.active and cross_flow else None
    if structure is None:
        structure = default_structure(vessel)
    names = idf.STRUCTURES[structure] + (('cd',) if cross is not None else ())
    noise = tr.Noise(position_noise, heading_noise, velocity_noise,
                     velocity_noise / vessel.length)
    runs = tr.sail_set(vessel, noise, current, seed)
    fitted = idf.fit([runs[k][0] for k in tr.FIT_SET], names, window=window, span=span,
                     iv=iv, current=True, cross_flow=cross, velocities=velocities)
    refined = regression = None
    if output_error:
        regression = fitted
        if step is None:
            step = vessel.length / vessel.typical_speed / 40.0
        refined = oe.refine(fitted, [runs[k][0] for k in tr.FIT_SET], vessel.length,
                            window=window, segment=segment, step=step, cross_flow=cross)
        fitted = oe.applied(fitted, refined)
    validation = validate_runs(fitted, runs, window)
    advice = idf.advise(regression or fitted, [runs[k][0] for k in tr.FIT_SET],
                        [runs[k][0] for k in tr.STANDARD if k not in tr.FIT_SET],
                        window=window, span=span, current=True, cross_flow=cross)
    speed, direction = current
    return Result(vessel, fitted, {k: _true(vessel, k) for k in names},
                  (speed * math.cos(direction), speed * math.sin(direction)), validation,
                  {'structure': structure, 'position_noise': position_noise,
                   'heading_noise': heading_noise, 'velocity_noise': velocity_noise,
                   'current': current, 'window': window, 'span': span, 'iv': iv,
                   'seed': seed, 'cross_flow': cross is not None,
                   'output_error': bool(output_error), 'segment': segment, 'step': step,
                   'velocities': velocities},
                  refined, regression, runs, advice)


def validate_runs(fitted: idf.Fit, runs: dict, window: float) -> dict:
    """Return {held-out manoeuvre: identify.compare errors} of a fit's model on the trial set."""
    validation = {}
    for name in tr.STANDARD:
        if name in tr.FIT_SET:
            continue
        phases = [p for p in runs[name][1].phases(0) if p.phase != 'approach']
        validation[name] = validate(fitted, runs[name][0], phases[0].start, window).errors
    return validation


@dataclass
class Validation:
    """A held-out manoeuvre simulated with a fitted model: the errors and what to draw."""

    errors: dict  # identify.compare's
    start: int  # the sample the simulation starts from
    sim: object  # (n - start, 6) simulated states
    smooth: idf.Recording  # the recording with its smoothed velocities


def validate(fitted: idf.Fit, rec: idf.Recording, after: float, window: float) -> Validation:
    """Simulate a held-out recording with the fitted model from time after [s]; compare.

    after: where the manoeuvre's moment is first applied, the end of its approach (an
    open-loop simulation of a straight approach tells nothing, and on a directionally
    unstable hull, CyberShip II's, it only grows the smallest difference).
    """
    rt = idf.rates(rec, window, velocities=fitted.velocities)
    start, first = idf.first_state(rec, rt, after)
    sim = idf.simulate(fitted.model, rec, fitted.current, first, start)
    smooth = idf.Recording(rec.name, rec.t, rec.x, rec.y, rec.psi, rt.u, rt.v, rt.r,
                           rec.tau_u, rec.tau_r, rec.tau_v)
    return Validation(idf.compare(smooth, sim, start), start, sim, smooth)


def _form(options: dict) -> str:
    span = options['span']
    return f'integrated over {span:g} s' if span else 'at the samples'


def errors(result: Result) -> dict:
    """Return {coefficient: relative error of the fit} (nan where the true value is 0)."""
    out = {}
    for k, true in result.truth.items():
        val = result.fit.values[k]
        out[k] = (val - true) / abs(true) if true else math.nan
    return out


def table(result: Result) -> str:
    """Return the printout: coefficients, current, identifiability, validation."""
    f, o = result.fit, result.options
    lines = [f'{result.vessel.name}: {o["structure"]} structure fitted on '
             f'{", ".join(f.recordings)} ({f.samples} equations per line; velocities '
             f'from the {f.velocities}, filter {o["window"]:g} s, {_form(o)}, '
             f'{f.iv_done} of {o["iv"]} IV iterations)',
             f'noise: position {o["position_noise"]:g} m, heading '
             f'{math.degrees(o["heading_noise"]):g} deg, velocity {o["velocity_noise"]:g} m/s',
             f'{"coefficient":>12} {"true":>12} {"fitted":>12} {"error":>9} '
             f'{"std err":>10} {"VIF":>9}']
    err = errors(result)
    for k in f.names:
        e = f'{100 * err[k]:+8.2f}%' if math.isfinite(err[k]) else \
            f'{f.values[k] - result.truth[k]:+9.3g}'
        lines.append(f'{k:>12} {result.truth[k]:12.5g} {f.values[k]:12.5g} {e:>9} '
                     f'{f.stderr[k]:10.3g} {f.vif[k]:9.3g}')
    lines.append(f'{"current":>12} ({result.current[0]:.4f}, {result.current[1]:.4f}) m/s, '
                 f'fitted ({f.current[0]:.4f}, {f.current[1]:.4f}) +- '
                 f'({f.current_stderr[0]:.2g}, {f.current_stderr[1]:.2g})')
    if result.refined is not None:
        r = result.refined
        lines.append(f'refined by output error: {r.segments} segments of {o["segment"]:g} s '
                     f'simulated at {o["step"]:.3g} s, cost {r.cost_start:.4g} -> {r.cost:.4g} '
                     f'in {r.evaluations} evaluations (standard errors from its Jacobian; '
                     f'R^2, VIF and identifiability from the regression)')
    lines.append('fit R^2 (surge, sway, yaw): ' + ', '.join(
        f'{r:.5f}' if math.isfinite(r) else '-' for r in f.r2))
    bad = f.not_identifiable()
    lines.append('not identifiable from this trial set: ' +
                 ('; '.join(f'{k} ({why})' for k, why in bad) if bad else 'none'))
    lines += advice_lines(result.advice)
    if f.clipped:
        lines.append(f'clipped to 0 (fitted negative): {", ".join(f.clipped)}')
    return '\n'.join(lines + validation_lines(result.validation))


def advice_lines(advice: dict) -> list:
    """Return the printed lines of identify.advise's answer (none for no advice asked)."""
    out = []
    for k, a in (advice or {}).items():
        if a is None:
            out.append(f'  {k}: no held-out manoeuvre separates it better; a trial that '
                       f'excites it more (another speed, a larger angle) would')
        else:
            name, vif_now, vif_then, now, then = a
            out.append(f'  {k}: adding {name} to the fit would bring its VIF from '
                       f'{vif_now:.3g} to {vif_then:.3g} (its standard error from '
                       f'{100 * now:.3g} % to {100 * then:.3g} % of it)')
    return (['which trial would pin them down (each held-out manoeuvre added to the fit):']
            + out) if out else []


def validation_lines(validation: dict) -> list:
    """Return the printout of the validation: {manoeuvre: identify.compare errors}."""
    lines = ['validation on held-out manoeuvres (simulated against recorded):']
    for name, e in validation.items():
        if e['diverged']:
            lines.append(f'  {name:30s} the simulation of the fitted model diverged')
            continue
        lines.append(f'  {name:30s} heading RMS {e["heading_rms"]:6.3f} deg (max '
                     f'{e["heading_max"]:6.3f}), surge RMS {100 * e["surge_rel"]:6.3f} % (mean '
                     f'{100 * e["surge_mean_rel"]:.3f} %) of the speed, yaw rate RMS '
                     f'{math.degrees(e["yaw_rate_rms"]):.3f} deg/s, position at the end '
                     f'{e["position_end"]:7.3f} m')
    return lines


#: The half-width of a 95 % confidence interval in standard errors.
Z95 = 1.96


def interval_lines(fit: idf.Fit, truth: dict = None) -> list:
    """Return the coefficients with 95 % confidence intervals (+- 1.96 standard errors).

    truth: {coefficient: true value} where known (a SIL run): its error is printed too. The
    intervals take the residuals as independent, so they are optimistic for filtered
    samples.
    """
    lines = [f'{"coefficient":>12} {"fitted":>12} {"95 % interval (+- 1.96 SE)":>30} '
             f'{"VIF":>9}' + (f' {"true":>12} {"error":>9}' if truth else '')]
    for k in fit.names:
        value, half = fit.values[k], Z95 * fit.stderr[k]
        line = (f'{k:>12} {value:12.5g} {f"[{value - half:.5g}, {value + half:.5g}]":>30} '
                f'{fit.vif[k]:9.3g}')
        if truth and k in truth:
            true = truth[k]
            err = f'{100 * (value - true) / abs(true):+8.2f}%' if true else f'{value:+9.3g}'
            line += f' {true:12.5g} {err:>9}'
        lines.append(line)
    return lines


def hull_dict(model: ManoeuvringModel) -> dict:
    out = {}
    for fl in fields(ManoeuvringModel):
        if fl.name == 'cross_flow':
            continue
        value = float(getattr(model, fl.name))
        if value != 0.0 or fl.name in idf.PAPER:
            out[fl.name] = float(f'{value:.6g}')
    cf = model.cross_flow
    if cf.active:
        out['cross_flow'] = {'cd': float(f'{cf.cd:.6g}'), 'length': cf.length,
                             'draft': cf.draft, 'density': cf.density, 'strips': cf.strips}
    return out


def vessel_data(result: Result) -> dict:
    """Return the vessel file's data: the library file's, with the hull fitted."""
    v, f, o = result.vessel, result.fit, result.options
    worst = max(result.validation.items(), key=lambda kv: kv[1]['heading_rms'])
    val = '; '.join(f'{n}: heading RMS {e["heading_rms"]:.3g} deg, surge RMS '
                    f'{100 * e["surge_rel"]:.3g} %' for n, e in result.validation.items())
    bad = ', '.join(k for k, _ in f.not_identifiable()) or 'none'
    return fitted_vessel_data(
        v.name, f.model, f'{v.name}_identified',
        f'{v.name} identified from open-loop SIL trials ({v.description})',
        f'identified by scripts/identify_vessel.py from SIL trials of the library vessel '
        f'{v.name!r}',
        (f'Identified, not measured: the {o["structure"]} structure'
         f'{" with the cross-flow drag coefficient" if "cd" in f.names else ""} '
         f'fitted by regression of the equations of motion (velocities from the '
         f'{f.velocities}, filter {o["window"]:g} s, {_form(o)}, '
         f'{o["iv"]} instrumental-variable iterations'
         f'{", refined by output error" if result.refined is not None else ""}) '
         f'on the trials {", ".join(f.recordings)}, with odometry noise '
         f'{o["position_noise"]:g} m, '
         f'{math.degrees(o["heading_noise"]):g} deg, {o["velocity_noise"]:g} m/s and '
         f'a fitted current ({f.current[0]:.4g}, {f.current[1]:.4g}) m/s. Fit R^2 '
         f'surge {f.r2[0]:.4f}, yaw {f.r2[2]:.4f}. Not identifiable from these '
         f'trials: {bad}. Validated by simulation on held-out manoeuvres: {val} '
         f'(worst: {worst[0]}). The limits, thrusters, nominal point and gains are '
         f"the library file's; the coefficients not fitted are 0."))


def fitted_vessel_data(base: str, model: ManoeuvringModel, name: str, description: str,
                       reference: str, notes: str) -> dict:
    """Return a vessel file's data: the base vessel file's, with the fitted hull.

    base: a library name or a vessel file, whose limits, thrusters, nominal point and gains
    are kept; reference and notes: the provenance (the file's source).
    """
    from ship_sil.scenario import load_yaml_file
    from ship_sil.vessels import vessel_file
    data = dict(load_yaml_file(vessel_file(base), 'vessel file'))
    data['name'] = name
    data['description'] = description
    data['hull'] = hull_dict(model)
    data['source'] = {'reference': reference, 'url': '', 'notes': notes}
    return data


def write_vessel(result: Result, path: Path) -> Path:
    """Write the fitted vessel file; return its path."""
    return write_vessel_file(vessel_data(result), path,
                             f'{result.vessel.name} identified from open-loop SIL trials '
                             f'(scripts/identify_vessel.py)')


def write_vessel_file(data: dict, path: Path, header: str) -> Path:
    """Write a vessel file's data under a one-line comment; return its path."""
    from ship_sil import yaml_io
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = yaml_io.dump(data, sort_keys=False, allow_unicode=True, width=96)
    path.write_text(f'# {header}\n{text}')
    return path
