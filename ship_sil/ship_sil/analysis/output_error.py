"""Output-error refinement of a fitted hull: the coefficients whose simulation matches the trials.

The regression of :mod:`ship_sil.analysis.identify` solves the equations of motion at
filtered velocities and rates; with pose noise on short or fast manoeuvres what is left of
those rates is too little to pin every coefficient (a hull with a time constant of a second,
zig-zags of 20 s). An output-error fit asks instead which coefficients make the model's own
simulation under the recorded wrench follow the recorded motion: the noise then only adds to
the residual, it does not bias the regressors.

**Segments.** Each recording is cut into segments of ``segment`` seconds (multiple
shooting): each segment is simulated from the smoothed state at its start
(:func:`identify.rates`, from the velocities the regression used), its first velocities
free (offsets the solver fits), so an open-loop simulation of a directionally unstable hull
does not grow one small difference over a whole trial, and a bad start does not lose the
fit.

**Residuals.** At every ``step`` of a segment: the heading error [rad] and the position
errors over the hull's length. Heading and track are what a skipper judges a model by and
what the held-out validation measures; they carry the pose noise only as noise.

**The solution.** :func:`scipy.optimize.least_squares` (trust region reflective) over the
coefficients and the constant current, from the regression's values (any it clipped kept at
their bounds), each coefficient scaled by its start; the damping and the masses bounded to
their valid ranges. A simulation that diverges gives a large residual, not an exception.
Standard errors from the Jacobian at the solution.
"""

from dataclasses import dataclass, replace
import math

import numpy as np
from scipy.optimize import least_squares
from ship_core.config import ConfigError

from ship_sil.analysis import identify as idf

#: The residual of a sample whose simulation diverged (a bounded penalty keeps the solver's
#: steps finite).
DIVERGED = 10.0
#: Coefficients that must be positive (the masses of the diagonal).
POSITIVE = ('m11', 'm22', 'm33')
#: Upper bounds of coefficients (those of ship_core.manoeuvring.CrossFlow).
UPPER = {'cd': 10.0}


@dataclass
class Refined:
    """The result of :func:`refine`: the refined coefficients and what the solver did."""

    names: tuple
    values: dict
    stderr: dict
    current: tuple  # (Vx, Vy) [m/s]
    model: object  # ManoeuvringModel
    cost_start: float  # half the sum of squared residuals at the regression's values
    cost: float  # and at the solution
    evaluations: int
    segments: int


def _segments(recordings, window, segment, step, velocities='odometry'):
    """Return [(part, first state, U)] of every segment of the recordings.

    part: the segment as a Recording sampled every ``step`` seconds (a whole number of
    periods, the pose as measured, the wrench the mean over each step: the same impulse).
    """
    out = []
    for rec in recordings:
        rt = idf.rates(rec, window, velocities=velocities)
        k = max(1, int(round(step / rec.period)))
        n = max(2, int(round(segment / rec.period / k))) * k
        usable = np.nonzero(rt.keep)[0]
        if len(usable) < 2:
            continue
        speed = float(np.mean(np.hypot(rt.u[usable], rt.v[usable])))
        if not speed > 0:
            continue
        a, end = int(usable[0]), int(usable[-1])
        while a + 2 * k <= end:
            if not rt.keep[a]:
                a += 1
                continue
            b = a + min(n, (end - a) // k * k)
            idx = np.arange(a, b + 1, k)

            def held(w):  # the mean wrench over each step from idx[i] to idx[i + 1]
                cum = np.concatenate([[0.0], np.cumsum(w[a:b])])
                m = (cum[k::k] - cum[:-k:k]) / k
                return np.concatenate([m, [w[b]]])
            part = idf.Recording(rec.name, rec.t[idx], rec.x[idx], rec.y[idx], rec.psi[idx],
                                 rt.u[idx], rt.v[idx], rt.r[idx], held(rec.tau_u),
                                 held(rec.tau_r), held(rec.tau_v))
            first = (rec.x[a], rec.y[a], rt.psi[a], rt.u[a], rt.v[a], rt.r[a])
            out.append((part, first, speed))
            a = b
    return out


def cost(fit: idf.Fit, recordings, length: float, window: float = 1.0,
         segment: float = 30.0, step: float = 0.1, cross_flow=None) -> float:
    """Return half the sum of the squared output errors of a fit's model on recordings.

    The residual :func:`refine` starts from: the segments simulated from their smoothed
    first states, nothing refined.
    """
    return refine(fit, recordings, length, window, segment, step, cross_flow,
                  max_evaluations=0).cost_start


def fit_delay(recordings, delays, length: float, structure='paper', window: float = 1.0,
              segment: float = 30.0, step: float = 0.1, refined: int = 0,
              **options) -> tuple:
    """Fit an input delay and the coefficients: return (delay [periods], Fit, {delay: cost}).

    For each delay of ``delays`` (periods) the coefficients are fitted by regression
    (:func:`identify.fit`, ``options``) on the recordings with their wrench delayed by it
    (:func:`identify.delayed`); the delay chosen is the one whose fit's simulation follows
    the recorded poses best (:func:`cost`: the regression's own residual is biased by pose
    noise, the simulation's is not); with ``refined`` > 0 each fit is first refined by
    output error (:func:`refine`, at most that many evaluations) and the cost is the
    refined one (slower; what pose noise needs). A delay whose fit is no valid hull costs
    infinity; if every one fails, the last FitError is raised. The Fit returned is the
    chosen delay's (refined when asked).
    """
    delays = sorted({int(d) for d in delays})
    if not delays or delays[0] < 0:
        raise ConfigError(f'delays: expected periods >= 0, got {delays!r}')
    costs, fits, error = {}, {}, None
    cross = options.get('cross_flow')
    for d in delays:
        recs = [idf.delayed(r, d) for r in recordings]
        try:
            fits[d] = idf.fit(recs, structure, window=window, **options)
        except idf.FitError as exc:
            costs[d], error = math.inf, exc
            continue
        if refined > 0:
            r = refine(fits[d], recs, length, window, segment, step, cross,
                       max_evaluations=refined)
            fits[d], costs[d] = applied(fits[d], r), r.cost
        else:
            costs[d] = cost(fits[d], recs, length, window, segment, step, cross)
    if not fits:
        raise error
    best = min(fits, key=lambda d: costs[d])
    return best, fits[best], costs


def refine(fit: idf.Fit, recordings, length: float, window: float = 1.0,
           segment: float = 30.0, step: float = 0.1, cross_flow=None,
           max_evaluations: int = 40,
           current: bool = True) -> Refined:
    """Refine a regression's coefficients (and current) by output error on recordings.

    length: the hull's length [m] (the yaw-rate scale). window: the smoothing filter's
    length [s] (the segments' first states and the velocities compared). segment: the
    length of each simulated segment [s]. step: the simulation's step and the spacing of
    the samples compared [s] (a whole number of the recordings' periods).
    max_evaluations: of the residual (the Jacobian's included), a bound on the time taken.
    """
    if not length > 0:
        raise ConfigError(f'length: expected a positive hull length, got {length!r}')
    if not (segment > 0 and step > 0):
        raise ConfigError('segment and step: expected positive times [s]')
    names = tuple(fit.names)
    cross = cross_flow
    segs = _segments(recordings, window, segment, step, fit.velocities)
    if not segs:
        raise ConfigError('recordings: no segment to simulate (too short for the filter)')
    start_values = dict(fit.values)
    for k in idf.NON_NEGATIVE:
        if k in start_values and start_values[k] < 0.0:
            start_values[k] = 0.0
    x0 = np.array([start_values[k] for k in names] + (list(fit.current) if current else []))
    lower = np.full(len(x0), -np.inf)
    upper = np.full(len(x0), np.inf)
    for i, k in enumerate(names):
        if k in idf.NON_NEGATIVE:
            lower[i] = 0.0
        if k in POSITIVE:
            lower[i] = 1e-6 * max(abs(x0[i]), 1.0)
        upper[i] = UPPER.get(k, np.inf)
    if current:
        lower[-2:], upper[-2:] = -10.0, 10.0
    x0 = np.clip(x0, lower, upper)
    scale = np.maximum(np.abs(x0), 1e-3 * max(np.max(np.abs(x0[:len(names)])), 1.0))
    if current:
        scale[-2:] = 0.05
    rows = [3 * len(seg[0].t) for seg in segs]
    size = sum(rows)
    p = len(x0)
    # each segment's first velocities (u, v, r) are free too (multiple shooting): offsets
    # from the smoothed state, which a filtered noisy pose gets a little wrong
    x0 = np.concatenate([x0, np.zeros(3 * len(segs))])
    lower = np.concatenate([lower, np.full(3 * len(segs), -np.inf)])
    upper = np.concatenate([upper, np.full(3 * len(segs), np.inf)])
    scale = np.concatenate([scale] + [[0.01 * sp, 0.01 * sp, 0.01 * sp / length]
                                      for _, _, sp in segs])
    sparsity = np.zeros((size, len(x0)), bool)
    sparsity[:, :p] = True
    row = 0
    for j, n in enumerate(rows):
        sparsity[row:row + n, p + 3 * j:p + 3 * j + 3] = True
        row += n

    def residual(x):
        values = dict(zip(names, x[:len(names)]))
        vc = tuple(x[len(names):p]) if current else fit.current
        try:
            model, _ = idf._model(values, fit.base, cross)
        except ConfigError:
            return np.full(size, DIVERGED)
        out = []
        for j, (part, first, speed) in enumerate(segs):
            d = x[p + 3 * j:p + 3 * j + 3]
            start = (first[0], first[1], first[2], first[3] + d[0], first[4] + d[1],
                     first[5] + d[2])
            sim = idf.simulate(model, part, vc, start)
            e = np.column_stack([
                np.angle(np.exp(1j * (sim[:, 2] - part.psi))),
                (sim[:, 0] - part.x) / length,
                (sim[:, 1] - part.y) / length]).ravel()
            out.append(np.where(np.isfinite(e), np.clip(e, -DIVERGED, DIVERGED), DIVERGED))
        return np.concatenate(out)

    r0 = residual(x0)
    if max_evaluations <= 0:
        return Refined(names, dict(zip(names, x0[:len(names)])), {k: math.nan for k in names},
                       tuple(fit.current), fit.model, 0.5 * float(r0 @ r0),
                       0.5 * float(r0 @ r0), 1, len(segs))
    sol = least_squares(residual, x0, bounds=(lower, upper), x_scale=scale, method='trf',
                        diff_step=1e-4, max_nfev=int(max_evaluations),
                        jac_sparsity=sparsity, tr_solver='lsmr', ftol=1e-6, xtol=1e-6)
    values = {k: float(v) for k, v in zip(names, sol.x[:len(names)])}
    vc = (float(sol.x[p - 2]), float(sol.x[p - 1])) if current else tuple(fit.current)
    dof = max(1, len(sol.fun) - len(sol.x))
    s2 = float(sol.fun @ sol.fun) / dof
    try:
        jac = sol.jac.toarray() if hasattr(sol.jac, 'toarray') else sol.jac
        cov = np.linalg.pinv(jac.T @ jac) * s2
        se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        se = np.full(len(sol.x), math.inf)
    model, _ = idf._model(values, fit.base, cross)
    return Refined(names, values, {k: float(s) for k, s in zip(names, se)}, vc, model,
                   0.5 * float(r0 @ r0), float(sol.cost), int(sol.nfev), len(segs))


def applied(fit: idf.Fit, refined: Refined) -> idf.Fit:
    """Return the regression's Fit with the refined coefficients, current and model."""
    return replace(fit, values=dict(refined.values), stderr=dict(refined.stderr),
                   current=refined.current, model=refined.model, clipped=())
