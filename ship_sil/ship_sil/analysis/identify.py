"""Identify a hull's ManoeuvringModel from recorded manoeuvres: regression, then validation.

The equations of motion of :class:`ship_core.manoeuvring.ManoeuvringModel` are linear in
its coefficients once the velocities through the water and their rates are known. Written
for one sample, with (u, v, r) relative to the water and (tau_u, tau_v, tau_r) the wrench
the actuators made:

    surge:  m11 u' - m22 v r - m23 r^2 + d11 u + x_uu |u|u + x_uuu u^3              = tau_u
    sway:   m22 v' + m23 r' + m11 u r + d22 v + d23 r + y_vv |v|v + y_rv |r|v
            + y_vr |v|r + y_rr |r|r - cd Y1(v, r)                                    = tau_v
    yaw:    m23 (v' + u r) + m33 r' + (m22 - m11) u v + d32 v + d33 r + n_vv |v|v
            + n_rv |r|v + n_vr |v|r + n_rr |r|r - cd N1(v, r)                          = tau_r

(Y1, N1: the cross-flow loads of :class:`ship_core.manoeuvring.CrossFlow` at cd = 1, for a
hull of known length and draft.) The three lines of every sample are stacked and solved by
weighted least squares for the coefficients of a chosen structure (:data:`STRUCTURES`), each
line weighted by the inverse of its residual's spread (two passes).

**Velocities and rates** come from a Savitzky-Golay filter
(:func:`scipy.signal.savgol_filter`, per manoeuvre, never across a gap), from one of two
sources (``velocities``):

* ``'odometry'`` (the default): the body velocities the odometry carries (its twist: a GNSS
  receiver's velocity over ground turned into the body frame, a gyro's or a ROT sentence's
  yaw rate), smoothed, and their rates u', v', r' the filter's first derivative. No pose is
  differentiated: what a fast, small boat needs (on the Otter, whose yaw time constant is
  1 s, velocities differentiated from a pose with 2 cm of noise leave no valid hull).
* ``'pose'``: pose (x, y, psi) differentiated: u = cos psi x' + sin psi y',
  v = -sin psi x' + cos psi y', r = psi', and their rates u' = cos psi x'' + sin psi y'' + r v,
  v' = -sin psi x'' + cos psi y'' - r u, r' = psi''. For odometry without velocities.

The heading is the smoothed pose's either way. Samples within the filter's half window of
a step of the wrench (a switch of the zig-zag, a new speed step: a change over one period
beyond :data:`STEP_SHARE` of its range, the tail of a thruster's lag being none; for a
controller's wrench, which changes in nearly every period, beyond 20 times its median change)
or of a manoeuvre's ends are left out: the filter blurs a step.

**Two forms.** The equations at the samples (``span`` None: the filtered accelerations), or
integrated from a sample a to b = a + span (``span`` s): M (nu(b) - nu(a)) plus trapezoid
integrals of the other terms equals the integral of the wrench as it was held over each
period. The integral form needs no second derivative: what pose noise leaves usable.

**Noise.** Noisy velocities in the regressors bias least squares (the masses low).
``iv`` instrumental-variable iterations remove the bias: the instruments are the regressors
of the fitted model's own simulation of each recording under its wrench, which carry none of
the measurement noise (an iteration whose simulation diverges is not made).

**Current.** A constant current (Vx, Vy) over ground is a nuisance parameter: the velocity
through the water is u - (cos psi Vx + sin psi Vy), v - (-sin psi Vx + cos psi Vy), its rate
u' - r v_c, v' + r u_c; the current that leaves the smallest weighted residual is found by
an outer search (variable projection: for each current, the coefficients are the linear
least-squares solution). It is identifiable only from manoeuvres with heading changes.

**Quality.** Each coefficient's standard error from the sandwich (A^T W A)^-1 S (A^T W A)^-1
(instruments in place of A after IV iterations), S by batch means: the residuals of
neighbouring equations are correlated (they share the filter's window and the integral's
span), so each recording's scores a_i e_i are summed over blocks of twice the filter's and
the span's samples before their outer products are taken; taken as independent they would
give intervals several times too narrow. The correlations
between coefficients and each one's variance inflation factor (VIF, the diagonal of the
inverse correlation matrix): a coefficient with a VIF above :data:`VIF_LIMIT` or a relative
standard error above :data:`REL_SE_LIMIT` is reported not identifiable from the trial set.

**Validation.** :func:`simulate` integrates a model with the plant's own derivative and
Runge-Kutta step (:func:`ship_plant.plant.make_derivative`, :func:`ship_plant.plant.rk4_step`)
under a recording's wrench and the fitted current, from a given sample and state
(:func:`first_state`); :func:`compare` gives the output errors (heading, surge speed, yaw
rate, position). :func:`recordings_from_bags` reads the recordings of lockstep bags.
"""

from dataclasses import dataclass, field, fields, replace
import math
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import savgol_filter
from ship_core.config import ConfigError
from ship_core.manoeuvring import CrossFlow, ManoeuvringModel
from ship_plant.plant import Current, Disturbance, make_derivative, rk4_step

PAPER = ('m11', 'm22', 'm33', 'd11', 'd22', 'd33')
COUPLED = PAPER + ('m23', 'd23', 'd32', 'x_uu', 'y_vv', 'n_rr')
NONLINEAR = COUPLED + ('x_uuu', 'y_rv', 'y_vr', 'y_rr', 'n_vv', 'n_rv', 'n_vr')
#: The coefficient sets a fit may solve for ('cd' may be added with a cross-flow geometry).
STRUCTURES = {'paper': PAPER, 'coupled': COUPLED, 'nonlinear': NONLINEAR}
#: A wrench that changes in more than this share of its periods is a controller's.
CONTROLLED = 0.9
#: A step of a trial's wrench: a change over one period beyond this share of its range.
STEP_SHARE = 0.02
#: Where the velocities of the regression come from (see the module's docstring).
VELOCITIES = ('odometry', 'pose')
VIF_LIMIT = 1e6
REL_SE_LIMIT = 0.1
#: Coefficients the model requires to be >= 0 (a fit below is clipped to 0 and reported).
NON_NEGATIVE = ('d11', 'd22', 'd33', 'x_uu', 'x_uuu', 'y_vv', 'n_rr', 'cd')


class FitError(ConfigError):
    """The fitted coefficients are not a valid hull (the trial set does not determine it).

    Raised by :func:`fit`, it carries the regression's :class:`Fit` (``fit``, its model
    None): what :mod:`ship_sil.analysis.output_error` may start from.
    """

    fit = None


@dataclass
class Recording:
    """One manoeuvre as recorded: uniform samples of pose, velocities and the made wrench.

    tau_*[i] is the wrench that acted from t[i] to t[i + 1] (what the actuators made).
    u, v, r are the body velocities over ground the odometry carries (its twist): what the
    fit smooths and differentiates with ``velocities='odometry'``; zero where the odometry
    has none (fit from the pose then).
    """

    name: str
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    tau_u: np.ndarray
    tau_r: np.ndarray
    tau_v: np.ndarray = None

    def __post_init__(self):
        for f in fields(self):
            if f.name != 'name' and getattr(self, f.name) is not None:
                setattr(self, f.name, np.asarray(getattr(self, f.name), dtype=float))
        if self.tau_v is None:
            self.tau_v = np.zeros_like(self.t)
        n = len(self.t)
        for f in fields(self):
            a = getattr(self, f.name)
            if f.name != 'name' and (a.ndim != 1 or len(a) != n):
                raise ConfigError(f'{self.name}: {f.name} has {a.shape} samples, t has {n}')
        if n < 3:
            raise ConfigError(f'{self.name}: {n} samples are too few')
        dt = np.diff(self.t)
        if not (np.all(np.isfinite(dt)) and dt.min() > 0
                and np.ptp(dt) <= 1e-6 * dt.mean()):
            raise ConfigError(f'{self.name}: the samples are not uniform in time (the fit '
                              f'needs a constant period; resample first)')

    @property
    def period(self) -> float:
        """Return the sampling period [s]."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1))


def recording_of_run(run, name: str = None) -> Recording:
    """Return the Recording of a bag's run (:func:`ship_sil.analysis.metrics.load_run`).

    The odometry of each control step and the wrench commanded for it: what the actuators
    made where the run had no limits, delay or thrusters (its ``plant/status`` says what
    was refused otherwise). A lockstep run's steps are uniform; a wall-clock run with
    irregular stamps or dropouts is refused (resample it first).
    """
    s = run.state
    return Recording(name or str(run.bag), run.t, s[:, 0], s[:, 1], s[:, 2], s[:, 3],
                     s[:, 4], s[:, 5], run.cmd[:, 0], run.cmd[:, 1])


def recordings_from_bags(bags) -> list:
    """Return the Recording of each bag (read with the analysis' reader, without ROS).

    :raises BagError: for a bag that is not readable or lacks odometry or commands
    :raises ConfigError: for a bag whose steps are not uniform in time
    """
    from ship_sil.analysis.metrics import load_run
    return [recording_of_run(load_run(Path(b)), str(b)) for b in bags]


@dataclass
class Rates:
    """Body velocities over ground and their rates of one recording, and the usable samples."""

    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray
    du: np.ndarray
    dv: np.ndarray
    dr: np.ndarray
    tau: np.ndarray  # (n, 3): tau_u, tau_v, tau_r
    keep: np.ndarray  # bool mask: samples clear of the ends and of the wrench's steps
    h: float = 0.0  # period [s]
    span: int = None  # samples of an integral (None: the equations at the samples)
    starts: np.ndarray = None  # the samples used (derivative) or where integrals start


def rates(rec: Recording, window: float, polyorder: int = 3,
          velocities: str = 'odometry') -> Rates:
    """Return the smoothed velocities of a recording and their rates, by Savitzky-Golay.

    window: the filter's length [s]; polyorder: its polynomial's order; velocities: 'odometry'
    (the recorded body velocities smoothed, their rates the filter's derivative) or 'pose'
    (the pose differentiated once and twice).
    """
    if velocities not in VELOCITIES:
        raise ConfigError(f'velocities: expected one of {", ".join(VELOCITIES)}, got '
                          f'{velocities!r}')
    if velocities == 'odometry' and not (np.any(rec.u) or np.any(rec.v) or np.any(rec.r)):
        raise ConfigError(f'{rec.name}: the odometry carries no velocities (its twist is '
                          f'zero throughout); fit from the pose (velocities pose)')
    h = rec.period
    n = int(round(window / h)) // 2 * 2 + 1
    if n <= polyorder + 1:
        raise ConfigError(f'window: {window:g} s is {n} samples of {h:g} s; the filter of '
                          f'order {polyorder} needs more than {polyorder + 1}')
    if n > len(rec.t):
        raise ConfigError(f'{rec.name}: {len(rec.t)} samples are fewer than the filter '
                          f'window ({n})')

    def sg(a, d):
        return savgol_filter(a, n, polyorder, deriv=d, delta=h, mode='interp')
    psi = sg(rec.psi, 0)
    if velocities == 'odometry':
        u, v, r = sg(rec.u, 0), sg(rec.v, 0), sg(rec.r, 0)
        du, dv, dr = sg(rec.u, 1), sg(rec.v, 1), sg(rec.r, 1)
    else:
        xd, yd, r = sg(rec.x, 1), sg(rec.y, 1), sg(rec.psi, 1)
        xdd, ydd, dr = sg(rec.x, 2), sg(rec.y, 2), sg(rec.psi, 2)
        c, s = np.cos(psi), np.sin(psi)
        u, v = c * xd + s * yd, -s * xd + c * yd
        du, dv = c * xdd + s * ydd + r * v, -s * xdd + c * ydd - r * u
    tau = np.column_stack([rec.tau_u, rec.tau_v, rec.tau_r])
    keep = np.ones(len(rec.t), bool)
    half = n // 2 + 1
    keep[:half] = keep[-half:] = False
    # a step of the wrench: a change beyond 1e-6 of its size and, for a wrench that changes
    # in nearly every period (a controller's), 20 times its median change; for one that holds
    # (a trial's: piecewise constant, or a thruster's lag after each step), STEP_SHARE of its
    # range (the tail of a lag is no step)
    change = np.abs(np.diff(tau, axis=0))
    size = np.max(np.abs(tau), axis=0)
    moving = np.mean(change > 1e-9 * np.maximum(size, 1e-300), axis=0)
    limit = np.maximum(1e-6 * np.maximum(size, 1e-12),
                       np.where(moving > CONTROLLED, 20.0 * np.median(change, axis=0),
                                STEP_SHARE * np.ptp(tau, axis=0)))
    jumps = np.nonzero(np.any(change > limit, axis=1))[0]
    for j in jumps:  # tau[j + 1] differs from tau[j]: the step is at t[j + 1]
        keep[max(0, j + 1 - half):j + 1 + half] = False
    return Rates(psi, u, v, r, du, dv, dr, tau, keep, h)


def _columns(names, u, v, r, cross):
    """Return {name: per line (rate of u, v or r or None, integrand)} of the regression.

    A coefficient's column in a line is the rate of the named velocity (through the water)
    plus the integrand, both at the samples given (u, v, r through the water).
    """
    z = np.zeros_like(u)
    au, av, ar = np.abs(u), np.abs(v), np.abs(r)
    cols = {
        'm11': (('u', z), (None, u * r), (None, -u * v)),
        'm22': ((None, -v * r), ('v', z), (None, u * v)),
        'm33': ((None, z), (None, z), ('r', z)),
        'm23': ((None, -r * r), ('r', z), ('v', u * r)),
        'd11': ((None, u), (None, z), (None, z)),
        'd22': ((None, z), (None, v), (None, z)),
        'd33': ((None, z), (None, z), (None, r)),
        'd23': ((None, z), (None, r), (None, z)),
        'd32': ((None, z), (None, z), (None, v)),
        'x_uu': ((None, au * u), (None, z), (None, z)),
        'x_uuu': ((None, u ** 3), (None, z), (None, z)),
        'y_vv': ((None, z), (None, av * v), (None, z)),
        'y_rv': ((None, z), (None, ar * v), (None, z)),
        'y_vr': ((None, z), (None, av * r), (None, z)),
        'y_rr': ((None, z), (None, ar * r), (None, z)),
        'n_vv': ((None, z), (None, z), (None, av * v)),
        'n_rv': ((None, z), (None, z), (None, ar * v)),
        'n_vr': ((None, z), (None, z), (None, av * r)),
        'n_rr': ((None, z), (None, z), (None, ar * r)),
    }
    if 'cd' in names:
        unit = replace(cross, cd=1.0)
        loads = np.array([unit.loads(a, b) for a, b in zip(v, r)]).reshape(-1, 2)
        cols['cd'] = ((None, z), (None, -loads[:, 0]), (None, -loads[:, 1]))
    return {k: cols[k] for k in names}


@dataclass
class Fit:
    """The result of :func:`fit`."""

    names: tuple
    values: dict
    stderr: dict
    correlation: np.ndarray
    vif: dict
    current: tuple  # (Vx, Vy) [m/s]
    current_stderr: tuple
    residual_rms: tuple  # per line: surge [N], sway [N], yaw [N m]
    r2: tuple  # per line, of the fitted wrench against the made one (nan: no wrench)
    samples: int
    clipped: tuple  # coefficients clipped to 0
    iv_done: int  # instrumental-variable iterations made (fewer: a simulation diverged)
    base: ManoeuvringModel
    model: ManoeuvringModel = field(default=None)
    recordings: tuple = ()
    velocities: str = 'odometry'  # where the regression's velocities came from (VELOCITIES)

    def not_identifiable(self) -> list:
        """Return [(name, why)] of the coefficients the trial set does not determine."""
        out = []
        for k in self.names:
            val, se = self.values[k], self.stderr[k]
            if self.vif[k] > VIF_LIMIT:
                out.append((k, f'VIF {self.vif[k]:.3g} (correlated with '
                               f'{self._partner(k)})'))
            elif abs(val) > 0 and se > REL_SE_LIMIT * abs(val):
                out.append((k, f'standard error {se:.3g} is {se / abs(val):.0%} of it'))
            elif val == 0 and se > 0:
                out.append((k, f'0 within a standard error of {se:.3g}'))
        return out

    def _partner(self, k) -> str:
        i = self.names.index(k)
        row = np.abs(self.correlation[i]).copy()
        row[i] = 0.0
        j = int(np.argmax(row))
        return f'{self.names[j]}: {self.correlation[i, j]:+.4f}'


def _stack(blocks, weights) -> tuple:
    """Return (A, y) of the stacked regression, each line scaled by its weight."""
    a = np.concatenate([np.column_stack(b[0][i]) * weights[i] for b in blocks
                        for i in range(3)])
    y = np.concatenate([b[1][:, i] * weights[i] for b in blocks for i in range(3)])
    return a, y


def _residuals(blocks, theta) -> list:
    """Return the unweighted residual of each line (surge, sway, yaw) at theta."""
    return [np.concatenate([np.column_stack(b[0][i]) @ theta - b[1][:, i] for b in blocks])
            for i in range(3)]


def _batch_means(g, lengths, block) -> np.ndarray:
    """Return the sum over blocks of (sum of g's rows in the block)^T (the same).

    g: (rows, p), the rows of consecutive series of the given lengths (a recording's line);
    each series is cut into blocks of ``block`` rows (the last one shorter). Rows of one
    block are summed before their outer product: the covariance of the score with the
    correlation of neighbouring rows in it (a filtered sample shares its neighbours' raw
    samples), which the sum of each row's own outer product leaves out.
    """
    out = np.zeros((g.shape[1], g.shape[1]))
    row = 0
    for n in lengths:
        for a in range(row, row + n, block):
            s = g[a:min(a + block, row + n)].sum(axis=0)
            out += np.outer(s, s)
        row += n
    return out


def _solve(blocks, names, weights):
    """Return (theta, A_w, y_w, residual per line) of the weighted stacked regression."""
    a, y = _stack(blocks, weights)
    theta, *_ = np.linalg.lstsq(a, y, rcond=None)
    return theta, a, y, _residuals(blocks, theta)


def _blocks(prepared, names, current, cross):
    """Return [(per line [column per name], right-hand side (m, 3))] of each recording."""
    vx, vy = current
    out = []
    for rt in prepared:
        c, s = np.cos(rt.psi), np.sin(rt.psi)
        uc, vc = c * vx + s * vy, -s * vx + c * vy
        u, v, r = rt.u - uc, rt.v - vc, rt.r
        cols = _columns(names, u, v, r, cross)
        if rt.span is None:  # the equations at the samples: rates of the relative velocity
            rate = {'u': rt.du - r * vc, 'v': rt.dv + r * uc, 'r': rt.dr}
            idx = rt.starts
            per_line = [[(g if which is None else rate[which] + g)[idx]
                         for which, g in (cols[k][i] for k in names)] for i in range(3)]
            out.append((per_line, rt.tau[idx]))
            continue
        # the equations integrated from sample a to b = a + span: velocity changes and
        # integrals (trapezoid; the wrench held over each period as it was made)
        series = {'u': u, 'v': v, 'r': r}
        h = rt.h
        a = rt.starts
        b = a + rt.span

        def integral(g):
            cum = np.concatenate([[0.0], np.cumsum(0.5 * h * (g[1:] + g[:-1]))])
            return cum[b] - cum[a]
        per_line = []
        for i in range(3):
            line = []
            for k in names:
                which, g = cols[k][i]
                col = integral(g)
                if which:
                    col = col + series[which][b] - series[which][a]
                line.append(col)
            per_line.append(line)
        held = np.concatenate([np.zeros((1, 3)), np.cumsum(rt.tau * h, axis=0)])
        out.append((per_line, held[b] - held[a]))
    return out


def fit(recordings, structure='paper', window: float = 1.0, polyorder: int = 3,
        current: bool = True, cross_flow: CrossFlow = None, stride: int = 1,
        base: ManoeuvringModel = None, span: float = None, iv: int = 0,
        velocities: str = 'odometry') -> Fit:
    """Fit the coefficients of a structure to recordings; return a :class:`Fit`.

    structure: a key of :data:`STRUCTURES` or a tuple of coefficient names ('cd' needs
    cross_flow, the hull's length and draft). current: fit a constant current (else none).
    stride: use every stride-th usable sample. span: None for the equations at the
    samples (accelerations from the filter), else the equations integrated over span [s]
    (velocity changes and integrals, no second derivative: what survives pose noise). iv:
    iterations of instrumental variables (the instruments: the regressors of the fitted
    model's own simulation of each recording, free of the measurement noise; what removes
    the bias noisy regressors give least squares). base: the model whose other coefficients the
    fitted model keeps (default: ManoeuvringModel's defaults with every extra term 0).
    velocities: 'odometry' (the recorded velocities) or 'pose' (the pose differentiated).
    """
    names = tuple(STRUCTURES[structure]) if isinstance(structure, str) else tuple(structure)
    known = {f.name for f in fields(ManoeuvringModel)} - {'cross_flow'} | {'cd'}
    bad = [k for k in names if k not in known]
    if bad or not names:
        raise ConfigError(f'structure: {", ".join(bad) or "(none)"}: not coefficients of the '
                          f'model (one of {", ".join(sorted(known))})')
    if 'cd' in names and cross_flow is None:
        raise ConfigError('structure: cd needs the cross-flow geometry (length, draft)')
    cross = cross_flow if cross_flow is not None else CrossFlow()
    if not recordings:
        raise ConfigError('recordings: nothing to fit')
    if span is not None and not span > 0:
        raise ConfigError(f'span: expected a positive number of seconds, got {span!r}')
    prepared = []
    for rec in recordings:
        rt = rates(rec, window, polyorder, velocities)
        step = max(1, int(stride))
        if span is None:
            rt.starts = np.nonzero(rt.keep)[0][::step]
        else:
            rt.span = max(1, int(round(span / rt.h)))
            a = np.arange(len(rec.t) - rt.span)
            rt.starts = a[rt.keep[a] & rt.keep[a + rt.span]][::step]
        prepared.append(rt)
    count = sum(len(p.starts) for p in prepared)
    if count < 3 * len(names):
        raise ConfigError(f'recordings: {count} usable samples are too few for '
                          f'{len(names)} coefficients')

    def weights_of(res):  # each line by its residual's spread, at most 1000 times another's
        spread = [float(np.sqrt(np.mean(e * e))) for e in res]
        floor = max(1e-3 * max(spread), 1e-12)
        return [1.0 / max(x, floor) for x in spread]

    w = [1.0, 1.0, 1.0]
    theta, _, _, res = _solve(_blocks(prepared, names, (0.0, 0.0), cross), names, w)
    w = weights_of(res)
    vc = np.zeros(2)
    vc_se = (0.0, 0.0)
    if current:
        def resid(p):
            _, a, y, _ = _solve(_blocks(prepared, names, p, cross), names, w)
            th, *_ = np.linalg.lstsq(a, y, rcond=None)
            return a @ th - y
        sol = least_squares(resid, np.zeros(2), x_scale=0.1, diff_step=1e-4)
        vc = sol.x
        jac = sol.jac
        dof = max(1, len(sol.fun) - len(names) - 2)
        s2 = float(sol.fun @ sol.fun) / dof
        try:
            cov = np.linalg.inv(jac.T @ jac) * s2
            vc_se = tuple(float(np.sqrt(max(cov[i, i], 0.0))) for i in range(2))
        except np.linalg.LinAlgError:
            vc_se = (math.inf, math.inf)
    blocks = _blocks(prepared, names, tuple(vc), cross)
    theta, _, _, res = _solve(blocks, names, w)
    w = weights_of(res)  # second pass: each line by its own residual's spread
    theta, a, y, res = _solve(blocks, names, w)
    base = base if base is not None else ManoeuvringModel()
    iv_done = 0
    for _ in range(int(iv)):  # instruments: the regressors of the model's own simulation
        try:
            model, _ = _model(dict(zip(names, theta)), base, cross)
        except FitError:
            break  # the last estimate is no hull to simulate: keep it as it is
        sims = []
        for rec, rt in zip(recordings, prepared):
            first = (rec.x[0], rec.y[0], rt.psi[0], rt.u[0], rt.v[0], rt.r[0])
            states = simulate(model, rec, tuple(vc), first)
            if not np.all(np.isfinite(states)):
                break
            sim = Recording(rec.name, rec.t, *states.T, rec.tau_u, rec.tau_r, rec.tau_v)
            st = rates(sim, window, polyorder, velocities)
            st.span, st.starts = rt.span, rt.starts
            sims.append(st)
        if len(sims) < len(recordings):
            break  # the simulation diverged: no instruments from it
        z, _ = _stack(_blocks(sims, names, tuple(vc), cross), w)
        theta = np.linalg.solve(z.T @ a, z.T @ y)
        res = _residuals(blocks, theta)
        iv_done += 1
    if not iv_done:
        z = None
    info = a.T @ a
    inst = a if z is None else z
    block = 2 * (int(round(window / prepared[0].h)) + (prepared[0].span or 0)) // \
        max(1, int(stride)) + 1
    bread = np.linalg.pinv(inst.T @ a)
    meat = _batch_means(inst * (a @ theta - y)[:, None],
                        [len(b[1]) for b in blocks for _ in range(3)], block)
    cov = bread @ meat @ bread.T
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    d = np.sqrt(np.maximum(np.diag(info), 1e-300))
    corr_info = info / np.outer(d, d)
    inv = np.linalg.pinv(corr_info)
    vif = np.diag(inv)
    dn = np.sqrt(np.maximum(np.diag(inv), 1e-300))
    correlation = inv / np.outer(dn, dn)
    tau = np.concatenate([b[1] for b in blocks])
    r2 = []
    for i in range(3):
        ss = float(np.sum((tau[:, i] - tau[:, i].mean()) ** 2))
        r2.append(1.0 - float(np.sum(res[i] ** 2)) / ss if ss > 0 else math.nan)
    values = {k: float(x) for k, x in zip(names, theta)}
    out = Fit(names, values, {k: float(x) for k, x in zip(names, se)}, correlation,
              {k: float(x) for k, x in zip(names, vif)}, (float(vc[0]), float(vc[1])),
              vc_se, tuple(float(np.sqrt(np.mean(e * e))) for e in res), tuple(r2), count,
              (), iv_done, base, None, tuple(r.name for r in recordings), velocities)
    try:
        out.model, out.clipped = _model(values, base, cross)
    except FitError as exc:
        exc.fit = out  # the regression's values: a start for an output-error fit
        raise
    return out


def advise(fitted: Fit, recordings, candidates, **options) -> dict:
    """Return which further manoeuvre would pin down each coefficient a fit does not determine.

    For every coefficient of ``fitted.not_identifiable()``, each candidate recording (a
    manoeuvre not fitted on, e.g. a held-out one) is added to the recordings and the same
    structure fitted again (``options`` as for :func:`fit`, without instrumental variables:
    the question is what the manoeuvre adds to the information, not the bias). The answer is
    {name: (candidate's name, VIF now, VIF with it, relative standard error now, with it)}
    of the candidate that lowers its variance inflation factor most (what separates it from
    the coefficients it is confounded with), or None where none lowers it.
    """
    bad = [k for k, _ in fitted.not_identifiable()]
    if not bad or not candidates:
        return dict.fromkeys(bad)
    options = {'velocities': fitted.velocities, **options, 'iv': 0}

    def rel(f, k):
        return f.stderr[k] / abs(f.values[k]) if f.values[k] else math.inf
    tried = []
    for cand in candidates:
        try:
            tried.append((cand.name, fit(list(recordings) + [cand], fitted.names, **options)))
        except ConfigError:  # no valid hull with it, or too short: no advice from it
            continue
    out = {}
    for k in bad:
        best = min(tried, key=lambda nf: nf[1].vif[k], default=None)
        if best is None or not best[1].vif[k] < fitted.vif[k]:
            out[k] = None
        else:
            out[k] = (best[0], fitted.vif[k], best[1].vif[k], rel(fitted, k), rel(best[1], k))
    return out


def delayed(rec: Recording, samples: int) -> Recording:
    """Return rec with its wrench acting ``samples`` periods later (the first one held before).

    What a recording of the commanded wrench becomes when the actuators make it that much
    later: the wrench of t[i - samples] at t[i].
    """
    d = int(samples)
    if d < 0 or d >= len(rec.t):
        raise ConfigError(f'delay: {d} periods is outside 0 to {len(rec.t) - 1}')

    def shift(a):
        return np.concatenate([np.full(d, a[0]), a[:len(a) - d]]) if d else a
    return Recording(rec.name, rec.t, rec.x, rec.y, rec.psi, rec.u, rec.v, rec.r,
                     shift(rec.tau_u), shift(rec.tau_r), shift(rec.tau_v))


def _model(values: dict, base: ManoeuvringModel, cross: CrossFlow) -> tuple:
    """Return (ManoeuvringModel, clipped names) of fitted values (negative damping to 0)."""
    values = dict(values)
    clipped = tuple(k for k in NON_NEGATIVE if k in values and values[k] < 0.0)
    for k in clipped:
        values[k] = 0.0
    start = {fl.name: (0.0 if fl.name not in PAPER and fl.name != 'cross_flow'
                       else getattr(base, fl.name)) for fl in fields(ManoeuvringModel)}
    start['cross_flow'] = CrossFlow()
    try:
        if 'cd' in values:
            start['cross_flow'] = replace(cross, cd=values.pop('cd'))
        start.update(values)
        return ManoeuvringModel(**start), clipped
    except ConfigError as exc:
        raise FitError(f'the fitted coefficients are not a valid hull: {exc}') from None


def simulate(model: ManoeuvringModel, rec: Recording, current=(0.0, 0.0),
             initial=None, start: int = 0) -> np.ndarray:
    """Return the states (n - start, 6) of model sailed under rec's wrench from t[start].

    initial: (x, y, psi, u, v, r) over ground at t[start] (default: the recording's own).
    A simulation that diverges is NaN from where it does.
    """
    vx, vy = current
    speed = math.hypot(vx, vy)
    dist = Disturbance(current=Current(speed=min(speed, 10.0),
                                       direction=math.atan2(vy, vx))) if speed > 0 \
        else Disturbance()
    f = make_derivative(model, dist)
    k = start
    s = tuple(float(a) for a in (initial if initial is not None else
                                 (rec.x[k], rec.y[k], rec.psi[k], rec.u[k], rec.v[k],
                                  rec.r[k])))
    out = np.full((len(rec.t) - k, 6), np.nan)
    out[0] = s
    t, tu, tr, tv = (a.tolist() for a in (rec.t, rec.tau_u, rec.tau_r, rec.tau_v))
    try:
        for i in range(k, len(t) - 1):
            s = rk4_step(f, t[i], s, t[i + 1] - t[i], tu[i], tr[i], None, tv[i])
            if not all(math.isfinite(a) and abs(a) < 1e12 for a in s):
                break  # diverged: NaN from here on
            out[i + 1 - k] = s
    except (ArithmeticError, ValueError):  # overflow, math domain error: diverged
        pass
    return out


def first_state(rec: Recording, rt: Rates, after: float = -math.inf) -> tuple:
    """Return (index, state) where a simulation of a recording starts.

    The first sample at or after time ``after`` clear of the filter's edge and of the
    wrench's steps, and the smoothed (x, y, psi, u, v, r) there (rt: the recording's
    :func:`rates`).
    """
    k = int(np.argmax(rt.keep & (rec.t >= after)))
    return k, (rec.x[k], rec.y[k], rt.psi[k], rt.u[k], rt.v[k], rt.r[k])


def compare(rec: Recording, sim: np.ndarray, start: int = 0) -> dict:
    """Return the output errors of a simulation from sample start against a recording.

    diverged (the simulation did: the errors are NaN), heading_rms [deg], heading_max [deg],
    surge_rms [m/s], surge_rel (surge RMS over the
    recording's mean speed), surge_mean_rel (the mean surge error over it), yaw_rate_rms
    [rad/s], position_rms and position_end [m].
    """
    k = start
    dpsi = np.degrees(sim[:, 2] - rec.psi[k:])
    du = sim[:, 3] - rec.u[k:]
    dpos = np.hypot(sim[:, 0] - rec.x[k:], sim[:, 1] - rec.y[k:])
    mean_speed = float(np.mean(np.hypot(rec.u[k:], rec.v[k:])))
    return {'diverged': bool(not np.all(np.isfinite(sim))),
            'heading_rms': float(np.sqrt(np.mean(dpsi ** 2))),
            'heading_max': float(np.max(np.abs(dpsi))),
            'surge_rms': float(np.sqrt(np.mean(du ** 2))),
            'surge_rel': float(np.sqrt(np.mean(du ** 2)) / mean_speed) if mean_speed > 0
            else math.nan,
            'surge_mean_rel': float(abs(np.mean(du)) / mean_speed) if mean_speed > 0
            else math.nan,
            'yaw_rate_rms': float(np.sqrt(np.mean((sim[:, 5] - rec.r[k:]) ** 2))),
            'position_rms': float(np.sqrt(np.mean(dpos ** 2))),
            'position_end': float(dpos[-1])}
