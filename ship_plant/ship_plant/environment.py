"""Random processes of the environment and of the odometry sensor, all from one seed.

* :class:`GaussMarkovProcess`: a first-order Gauss-Markov process x_dot = -x / tau + w,
  sampled exactly at the control period h: x_{k+1} = a x_k + sigma sqrt(1 - a^2) n_k with
  a = exp(-h / tau), n_k ~ N(0, 1), and x_0 ~ N(0, sigma^2), so the process is stationary
  from the first step: mean 0, standard deviation sigma, autocorrelation exp(-|lag| / tau).
* :class:`Environment`: the processes of a :class:`ship_plant.plant.Disturbance` (current
  variation per odom-frame component, wind gusts, wave-drift variation). Each step it hands
  the plant a *segment*: the values at the start of the step and their constant rates to the
  next sample, so the plant interpolates linearly within the step.
* :class:`OdometryNoise` and :class:`OdometrySensor`: what a navigation system adds to the
  true state: Gaussian noise on pose and velocities and whole samples dropped.

Every process draws from its own stream, spawned from the seed (numpy SeedSequence), so
turning one process on or off does not change the sample paths of the others, and the same
seed gives the same run.
"""

from dataclasses import dataclass
import math

import numpy as np

from ship_core.config import param, validate

#: Stream numbers spawned from the seed (fixed, so that a stream never shifts).
STREAM_CURRENT_X, STREAM_CURRENT_Y, STREAM_GUST, STREAM_DRIFT, STREAM_ODOMETRY = range(5)


def _rng(seed: int, stream: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), stream]))


class GaussMarkovProcess:
    """Exact discrete sampling of a first-order Gauss-Markov process at period h."""

    def __init__(self, sigma: float, tau: float, period: float, rng: np.random.Generator):
        self.a = math.exp(-period / tau)
        self.b = sigma * math.sqrt(1.0 - self.a * self.a)
        self.rng = rng
        self.value = sigma * float(rng.standard_normal())

    def step(self) -> float:
        """Advance one period and return the new value."""
        self.value = self.a * self.value + self.b * float(self.rng.standard_normal())
        return self.value

    def sample(self, n: int) -> np.ndarray:
        """Return the next n values (for tests and statistics)."""
        return np.array([self.step() for _ in range(n)])


class Environment:
    """The random processes of a Disturbance, stepped once per control period."""

    def __init__(self, disturbance, period: float, seed: int = 0, t0: float = 0.0):
        d = disturbance
        self.period = period
        self.t = t0
        self.procs = [None] * 4  # current x, current y, gust, drift
        if d.current.variation.sigma > 0:
            v = d.current.variation
            self.procs[0] = GaussMarkovProcess(v.sigma, v.tau, period, _rng(seed,
                                                                            STREAM_CURRENT_X))
            self.procs[1] = GaussMarkovProcess(v.sigma, v.tau, period, _rng(seed,
                                                                            STREAM_CURRENT_Y))
        if d.wind.gust.sigma > 0:
            g = d.wind.gust
            self.procs[2] = GaussMarkovProcess(g.sigma, g.tau, period, _rng(seed, STREAM_GUST))
        if d.wave_drift.variation.sigma > 0:
            w = d.wave_drift.variation
            self.procs[3] = GaussMarkovProcess(w.sigma, w.tau, period, _rng(seed, STREAM_DRIFT))
        self.active = any(p is not None for p in self.procs)
        self.values = [p.value if p is not None else 0.0 for p in self.procs]

    def segment(self) -> tuple:
        """Return this step's segment and advance to the next step.

        The segment is (t_k, cx, cy, cx_rate, cy_rate, gust, gust_rate, drift, drift_rate):
        each process's value at t_k and its constant rate to the value at t_k+1.
        """
        now = self.values
        nxt = [p.step() if p is not None else 0.0 for p in self.procs]
        h = self.period
        seg = (self.t, now[0], now[1], (nxt[0] - now[0]) / h, (nxt[1] - now[1]) / h,
               now[2], (nxt[2] - now[2]) / h, now[3], (nxt[3] - now[3]) / h)
        self.values = nxt
        self.t += h
        return seg


@dataclass(frozen=True)
class OdometryNoise:
    """Imperfections of the navigation data the controller gets (0: perfect)."""

    position_sigma: float = param(0.0, 'standard deviation of x and y', 'm', ge=0.0)
    heading_sigma: float = param(0.0, 'standard deviation of the heading', 'rad', ge=0.0)
    velocity_sigma: float = param(0.0, 'standard deviation of u and v', 'm/s', ge=0.0)
    yaw_rate_sigma: float = param(0.0, 'standard deviation of r', 'rad/s', ge=0.0)
    dropout: float = param(0.0, 'probability that a sample is lost', ge=0.0, lt=1.0)

    def __post_init__(self):
        validate(self)

    @property
    def active(self) -> bool:
        """Tell whether the odometry differs from the true state at all."""
        return any((self.position_sigma, self.heading_sigma, self.velocity_sigma,
                    self.yaw_rate_sigma, self.dropout))


class OdometrySensor:
    """Turns the true state into the odometry the controller sees (or None: dropped)."""

    def __init__(self, noise: OdometryNoise, seed: int = 0):
        self.noise = noise
        self.rng = _rng(seed, STREAM_ODOMETRY)
        n = noise
        self.sigma = np.array([n.position_sigma, n.position_sigma, n.heading_sigma,
                               n.velocity_sigma, n.velocity_sigma, n.yaw_rate_sigma])
        self.drop_below = _normal_quantile(n.dropout)

    def measure(self, state: tuple):
        """Return the measured (x, y, psi, u, v, r), or None when the sample is dropped.

        Each call draws the same number of random numbers, dropped or not, so the noise of
        sample k does not depend on which earlier samples were dropped.
        """
        if not self.noise.active:
            return state
        draw = self.rng.standard_normal(7)
        if draw[6] < self.drop_below:
            return None
        x, y, psi, u, v, r = (float(v) for v in np.asarray(state) + self.sigma * draw[:6])
        if not math.isfinite(psi):  # an infinite heading has no quaternion: the reader sees NaN
            psi = math.nan
        return x, y, psi, u, v, r


def _normal_quantile(p: float) -> float:
    """Return Phi^-1(p) (p = 0: -inf), so that P(N(0, 1) < it) = p."""
    if p <= 0.0:
        return -math.inf
    from scipy.special import ndtri
    return float(ndtri(p))
