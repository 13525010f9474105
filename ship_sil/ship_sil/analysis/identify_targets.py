"""The identification targets: noisy SIL trials, a fitted hull, the route on the true vessel.

What ``scripts/identify_targets.py`` measures, per vessel of the library:

* **Trials and fit.** The standard trial set (:mod:`ship_sil.analysis.trial_runs`) sailed
  against the true vessel (its hull, limits and thrusters, the thrusters' lag included:
  the fit is given the wrench they made) with odometry noise of :data:`NOISE` (2 cm
  position, 0.5 deg heading, 0.01 m/s velocity) and a constant current the fit is not told
  (:data:`CURRENT`: 0.05 m/s towards 40 deg); the vessel's default structure fitted by
  regression and refined by output error (:func:`identify_report.identify`).
* **Coefficients** (the paper's ship): every coefficient of the paper structure within
  :data:`COEFFICIENT_TOLERANCE` (5 %) of the vessel file's.
* **Prediction:** the held-out 20/20 zig-zag to starboard simulated with the fitted model:
  heading RMS error below :data:`HEADING_RMS_DEG` (2 deg) and the mean surge speed error
  below :data:`SURGE_REL` (3 %) of the mean speed (the RMS surge error is printed too; it
  holds the measurement's own noise: the surge speed of a pose with 2 cm of noise,
  differentiated, spreads by about 3 % at 0.3 m/s even where the model is exact).
* **Tracking:** the vessel's harbour route (:func:`vessel_targets.scenario`, calm water, at
  the typical speed or the fastest of :data:`ROUTE_SPEEDS` the planner accepts with the
  vessel file's model) flown by the robust law on the true vessel twice: with the planner
  and controller configured from the fitted hull (its nominal model at the vessel's operating
  point), and from the vessel file's own; the largest distance to the path after capture (after
  :data:`vessel_targets.AFTER` s) with the fitted model within :data:`TRACKING_RATIO`
  (1.5) times the nominal's, or within :data:`TRACKING_FLOOR` (1 %) of the vessel's length:
  where the vessel file's nominal model is the plant's own (the paper's ship) the nominal
  error is round-off (micrometres), and no identified model can be within 1.5 times that.

A vessel whose fit is no valid hull is reported so, with the fit's own one-line reason.
"""

from dataclasses import replace
import math

from ship_core.config import ConfigError, to_dict
from ship_sil.analysis import identify as idf
from ship_sil.analysis import identify_report as report
from ship_sil.analysis import vessel_targets as vt
from ship_sil.analysis.targets import path_distance, run_offline
from ship_sil.vessels import load_vessel

#: Odometry noise of the trials: position [m], heading [deg], velocity [m/s].
NOISE = (0.02, 0.5, 0.01)
#: The current the fit is not told: speed [m/s], direction it flows towards [deg].
CURRENT = (0.05, 40.0)
COEFFICIENT_TOLERANCE = 0.05
HEADING_RMS_DEG = 2.0
SURGE_REL = 0.03
TRACKING_RATIO = 1.5
TRACKING_FLOOR = 0.01  # of the vessel's length
HELD_OUT_ZIGZAG = 'zigzag 20/20 starboard first'
#: The route's speeds tried, as shares of the typical speed, until the planner accepts the
#: route with the vessel file's own model (the KVLCC2's feedforward at its typical speed
#: exceeds its surge limit: docs/vessels.md).
ROUTE_SPEEDS = (1.0, 0.9, 0.8, 0.7, 0.6, 0.5)


def route_error(vessel, model=None, speed: float = None) -> dict:
    """Return the route flown on the true vessel: {'path_max_m', 'reference_max_m'} or why not.

    model: the planner's and controller's nominal ShipParams (default: the vessel file's).
    speed: the route's (default the vessel's typical speed).
    """
    data = vt.scenario(vessel.name, 'route', 0.0, speed)
    if model is not None:
        data['model'] = to_dict(model)
    sc, traj, failed = run_offline(data)
    if failed:
        return {'status': 'refused' if sc is None else 'failed', 'reason': failed['reason']}
    after = traj.t >= vt.AFTER
    geo = path_distance(traj.state[after, :2], sc.path, sc.duration)
    return {'status': 'ok', 'path_max_m': float(geo.max()),
            'reference_max_m': float(traj.position_error[after].max())}


def job(name: str) -> dict:
    """Identify one vessel and measure its targets; return the numbers (a worker's function)."""
    vessel = load_vessel(name)
    out = {'vessel': name}
    try:
        result = report.identify(vessel, position_noise=NOISE[0],
                                 heading_noise=math.radians(NOISE[1]),
                                 velocity_noise=NOISE[2],
                                 current=(CURRENT[0], math.radians(CURRENT[1])),
                                 output_error=True)
    except idf.FitError as exc:
        return {**out, 'status': 'no hull', 'reason': str(exc)}
    except ConfigError as exc:
        return {**out, 'status': 'refused', 'reason': str(exc)}
    errors = report.errors(result)
    out['structure'] = result.options['structure']
    out['errors'] = {k: e for k, e in errors.items() if math.isfinite(e)}
    zz = result.validation[HELD_OUT_ZIGZAG]
    out['zigzag'] = {k: zz[k] for k in ('heading_rms', 'surge_rel', 'surge_mean_rel',
                                        'diverged')}
    for share in ROUTE_SPEEDS:  # the fastest the vessel's limits can fly the route at
        out['route_speed'] = share * vessel.typical_speed
        out['nominal'] = route_error(vessel, None, out['route_speed'])
        if out['nominal']['status'] != 'refused':
            break
    fitted = replace(vessel, hull=result.fit.model)
    out['identified'] = route_error(vessel, fitted.nominal_model(), out['route_speed'])
    out['floor_m'] = TRACKING_FLOOR * vessel.length
    out['status'] = 'ok'
    return out


def verdicts(row: dict) -> dict:
    """Return {target: True/False} of one vessel's row (absent: not measured)."""
    if row['status'] != 'ok':
        return {}
    out = {}
    if row['structure'] == 'paper':
        out['coefficients'] = all(abs(e) <= COEFFICIENT_TOLERANCE
                                  for e in row['errors'].values())
    zz = row['zigzag']
    out['prediction'] = (not zz['diverged'] and zz['heading_rms'] < HEADING_RMS_DEG
                         and zz['surge_mean_rel'] < SURGE_REL)
    a, b = row['identified'], row['nominal']
    out['tracking'] = (a['status'] == 'ok' and b['status'] == 'ok'
                       and a['path_max_m'] <= max(TRACKING_RATIO * b['path_max_m'],
                                                  row['floor_m']))
    return out


def table_lines(rows: list) -> list:
    """Return the printed table of the rows."""
    lines = []
    for row in rows:
        head = f'  {row["vessel"]:<12}'
        if row['status'] != 'ok':
            lines.append(f'{head} {row["status"]}: {row["reason"]}')
            continue
        ok = verdicts(row)
        worst = max(row['errors'].items(), key=lambda kv: abs(kv[1]))
        lines.append(f'{head} {row["structure"]} structure, largest coefficient error '
                     f'{worst[0]} {100 * worst[1]:+.2f} %'
                     + (f' (target {100 * COEFFICIENT_TOLERANCE:g} %: '
                        f'{"met" if ok["coefficients"] else "missed"})'
                        if 'coefficients' in ok else ''))
        zz = row['zigzag']
        said = 'diverged' if zz['diverged'] else (
            f'heading RMS {zz["heading_rms"]:.2f} deg, mean surge error '
            f'{100 * zz["surge_mean_rel"]:.2f} % (RMS {100 * zz["surge_rel"]:.2f} %)')
        lines.append(f'{"":14} held-out 20/20 zig-zag: {said} (target < '
                     f'{HEADING_RMS_DEG:g} deg and < {100 * SURGE_REL:g} %: '
                     f'{"met" if ok["prediction"] else "missed"})')
        a, b = row['identified'], row['nominal']
        if a['status'] == 'ok' and b['status'] == 'ok':
            said = (f'{a["path_max_m"]:.3g} m with the fitted model, {b["path_max_m"]:.3g} m '
                    f'with the nominal ({a["path_max_m"] / b["path_max_m"]:.2f} x)')
        else:
            said = '; '.join(f'{k}: {r["status"]}: {r["reason"]}' for k, r in
                             (('fitted', a), ('nominal', b)) if r['status'] != 'ok')
        lines.append(f'{"":14} route on the true vessel at {row["route_speed"]:.3g} m/s, '
                     f'largest distance to the path after {vt.AFTER:g} s: {said} '
                     f'(target <= {TRACKING_RATIO:g} x or {row["floor_m"]:.3g} m: '
                     f'{"met" if ok["tracking"] else "missed"})')
    return lines
