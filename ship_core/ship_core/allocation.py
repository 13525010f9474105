"""Thrust allocation: a surge force and yaw moment in, one thrust per thruster out.

The controller commands (tau_u, tau_r); the thrusters (:class:`ship_core.thrusters.Thrusters`)
make tau = B f, B the 3 x m matrix of their columns (surge, sway, yaw per newton). The
allocation solves the surge and yaw rows, B_uN f = (tau_u, tau_r), for the thrusts f of
least norm (B_uN's pseudo-inverse; exact for two thrusters that are not in line), and keeps
each thrust within its range [T_min, T_max] by the saturation priority ``priority``:

* ``yaw_first``: the yaw moment is kept and the surge force scaled down, as far as needed,
  f = B+ (s tau_u, tau_r) with the largest s in [0, 1] that fits; if the yaw moment alone
  does not fit, it is scaled too (with tau_u = 0): a ship that cannot turn is not steered;
* ``surge_first``: the same with the roles swapped;
* ``weighted``: the bounded least-squares thrusts, min (W (B_uN f - tau))^2 within the
  ranges, W = diag(``surge_weight``, ``yaw_weight``) (cyclic coordinate descent from the
  scaled thrusts, each thrust minimising the error exactly within its range in turn).

The scaling keeps the direction of the thrusts of least norm; with more than two thrusters
a thrust that is out of range could also be moved along B_uN's null space, which this
allocation does not do (``weighted`` does). What the thrusters then make, B f, is the achieved
wrench; with a thruster that does not point along the hull it has a sway force too.
This module is the standard library only (the foundation's rule): the SIL's plant and a boat's
allocator node use it alike.
"""

from dataclasses import dataclass
import math
from typing import NamedTuple

from ship_core import rudder
from ship_core.config import param, validate
from ship_core.thrusters import Thrusters

PRIORITIES = ('yaw_first', 'surge_first', 'weighted')
#: Tolerance of the thrust ranges [N] and sweeps of the weighted allocation.
TOLERANCE = 1e-9
SWEEPS = 200


@dataclass(frozen=True)
class AllocationConfig:
    """How a wrench is shared out when the thrusters cannot make all of it."""

    priority: str = param('yaw_first', 'what is kept when a thrust saturates',
                          choices=PRIORITIES)
    surge_weight: float = param(1.0, 'weighted: weight of the surge force error', '1/N',
                                gt=0.0)
    yaw_weight: float = param(1.0, 'weighted: weight of the yaw moment error', '1/(N m)',
                              gt=0.0)

    def __post_init__(self):
        validate(self)


class Allocation(NamedTuple):
    """The thrusts of one allocation and the wrench they make."""

    thrusts: tuple  # [N] per thruster, within its range
    surge: float  # achieved surge force [N]
    sway: float  # achieved sway force [N]
    yaw: float  # achieved yaw moment [N m]
    saturated: bool  # the commanded wrench did not fit


class Allocator:
    """Allocate (tau_u, tau_r) to a set of thrusters (see the module docstring)."""

    def __init__(self, thrusters: Thrusters, config: AllocationConfig = AllocationConfig()):
        self.thrusters = thrusters
        self.config = config
        self.columns = thrusters.columns()  # (surge, sway, yaw) per newton, per thruster
        cu = [c[0] for c in self.columns]
        cr = [c[2] for c in self.columns]
        # The pseudo-inverse of B_uN = [cu; cr]: B^T (B B^T)^-1 (B of rank 2).
        a, b, d = _dot(cu, cu), _dot(cu, cr), _dot(cr, cr)
        det = a * d - b * b
        if not det > 1e-12 * max(a * d, 1e-300):
            raise ValueError('the thrusters cannot make a surge force and a yaw moment '
                             'independently (their surge and yaw rows are in line)')
        self.per_surge = [(d * u - b * r) / det for u, r in zip(cu, cr)]  # thrusts per N
        self.per_yaw = [(a * r - b * u) / det for u, r in zip(cu, cr)]  # thrusts per N m
        ranges = [thrusters.thrust_range(i) for i in range(thrusters.count)]
        self.low = [lo for lo, _ in ranges]
        self.high = [hi for _, hi in ranges]

    def _least_norm(self, tau_u: float, tau_r: float) -> list:
        return [tau_u * s + tau_r * y for s, y in zip(self.per_surge, self.per_yaw)]

    def _fits(self, f) -> bool:
        return all(lo - TOLERANCE <= x <= hi + TOLERANCE
                   for x, lo, hi in zip(f, self.low, self.high))

    def _largest_scale(self, fixed, scaled) -> float:
        """Return the largest s in [0, 1] with fixed + s scaled within the ranges (-1: none)."""
        lo, hi = 0.0, 1.0
        for a, b, low, high in zip(fixed, scaled, self.low, self.high):
            if abs(b) < 1e-15:
                if not low - TOLERANCE <= a <= high + TOLERANCE:
                    return -1.0
                continue
            s1, s2 = (low - a) / b, (high - a) / b
            lo, hi = max(lo, min(s1, s2)), min(hi, max(s1, s2))
        return hi if lo <= hi + 1e-12 else -1.0

    def allocate(self, tau_u: float, tau_r: float) -> Allocation:
        """Return the thrusts for (tau_u [N], tau_r [N m]) and the wrench they make."""
        f = self._least_norm(tau_u, tau_r)
        saturated = not self._fits(f)
        if saturated:
            f = self._scaled(tau_u, tau_r)
            if self.config.priority == 'weighted':
                f = self._weighted(f, tau_u, tau_r)
        f = [min(max(x, lo), hi) for x, lo, hi in zip(f, self.low, self.high)]
        surge, sway, yaw = (sum(c[j] * x for c, x in zip(self.columns, f)) for j in range(3))
        return Allocation(tuple(f), surge, sway, yaw, saturated)

    def _scaled(self, tau_u: float, tau_r: float) -> list:
        """Return the thrusts of yaw_first or surge_first (weighted starts from yaw_first)."""
        surge_first = self.config.priority == 'surge_first'
        kept = self._least_norm(tau_u, 0.0) if surge_first else self._least_norm(0.0, tau_r)
        cut = self._least_norm(0.0, tau_r) if surge_first else self._least_norm(tau_u, 0.0)
        s = self._largest_scale(kept, cut)
        if s >= 0.0:
            return [k + s * c for k, c in zip(kept, cut)]
        s = max(self._largest_scale([0.0] * len(kept), kept), 0.0)
        return [s * k for k in kept]

    def _weighted(self, f: list, tau_u: float, tau_r: float) -> list:
        """Return the bounded least-squares thrusts (cyclic coordinate descent from f)."""
        wu, wr = self.config.surge_weight ** 2, self.config.yaw_weight ** 2
        f = [min(max(x, lo), hi) for x, lo, hi in zip(f, self.low, self.high)]
        eu = sum(c[0] * x for c, x in zip(self.columns, f)) - tau_u
        er = sum(c[2] * x for c, x in zip(self.columns, f)) - tau_r
        for _ in range(SWEEPS):
            moved = 0.0
            for i, (cu, _, cr) in enumerate(self.columns):
                curvature = wu * cu * cu + wr * cr * cr
                if curvature <= 0.0:
                    continue
                new = f[i] - (wu * cu * eu + wr * cr * er) / curvature
                new = min(max(new, self.low[i]), self.high[i])
                delta = new - f[i]
                if delta:
                    f[i] = new
                    eu += cu * delta
                    er += cr * delta
                    moved = max(moved, abs(delta))
            if moved < TOLERANCE:
                break
        return f


def _dot(a, b) -> float:
    return sum(x * y for x, y in zip(a, b))


def thrust_limits(thrusters: Thrusters) -> tuple:
    """Return the largest |tau_u| [N] and |tau_r| [N m] the thrusters make, each alone.

    The symmetric limits a controller can be given: for each of the two, the largest
    magnitude whose least-norm thrusts stay in range both ways (ahead and astern, or to port
    and to starboard).
    """
    a = Allocator(thrusters)
    out = []
    for per_unit in (a.per_surge, a.per_yaw):
        largest = math.inf
        for d, low, high in zip(per_unit, a.low, a.high):
            if abs(d) > 1e-15:
                largest = min(largest, high / abs(d), -low / abs(d))
        out.append(largest)
    return tuple(out)


OUTPUTS = ('thrust', 'normalised')


def setpoint_values(thrusters: Thrusters, thrusts, output: str = 'thrust') -> list:
    """Return what each thruster is sent for its thrust [N]: newtons, or a command in [-1, 1].

    ``normalised``: the input the thrust curve needs (clipped to the range, zero inside the
    deadband) over n_max ahead or |n_min| astern, what an ESC or PWM driver takes.
    """
    if output == 'thrust':
        return [float(f) for f in thrusts]
    return [thrusters.normalised(i, thrusters.input_for(i, f)) for i, f in enumerate(thrusts)]


class SteeredAllocation(NamedTuple):
    """One allocation to thrusters of any kind: thrusts, angles and the wrench they make."""

    thrusts: tuple  # [N] per thruster, within its range
    angles: tuple  # [rad] per thruster: azimuth direction, rudder angle (fixed: its angle)
    surge: float  # achieved surge force [N]
    sway: float  # achieved sway force [N]
    yaw: float  # achieved yaw moment [N m]
    saturated: bool  # the commanded wrench did not fit (a thrust, an angle or a rudder)


class SteeredAllocator:
    """Allocate (tau_u, tau_r) to fixed thrusters, azimuths and propellers with rudders.

    1. The rudders take the yaw moment, at the inflow of the ship's velocity through the
       water and their propellers' thrust (``ship_core.rudder.angle_for``, the inverse of
       the lift curve, clipped to the range), shared in proportion to what each can make.
    2. The thrusts take what is left, in the extended-thrust formulation: one variable per
       fixed thruster and per propeller with a rudder (its thrust), two per azimuth (its
       force's components Fx, Fy), solved by least squares of least norm (the
       pseudo-inverse) over the rows surge and yaw, and sway (demanded 0) when there is an
       azimuth; the rudders' own sway force is then cancelled too. A row no thruster can
       make (a single propeller on the centre line has no yaw) is left to the rudders.
    3. A thrust out of range is met by ``priority`` as in :class:`Allocator`: the yaw
       moment kept and the surge force scaled down (``yaw_first``), the other way round
       (``surge_first``), or both scaled alike (``weighted``), by the largest scale in
       [0, 1] that fits (bisection: what fits is an interval).
    4. Each azimuth's force (Fx, Fy) becomes a direction and a thrust: of the direction and
       its reverse with the thrust negative (where the thruster makes thrust astern), the one
       in range nearest the azimuth's angle now; with neither in range the angle is clipped
       and the thrust is the force's component along it. Where the angles now are given (the
       plant), each azimuth's thrust is the force's component along the direction it points
       now, so that it does not push the wrong way while it turns.

    The wrench achieved is that of the thrusts at the angles now (given) or at the allocated
    angles, with the rudders' forces at the given inflow.
    """

    def __init__(self, thrusters: Thrusters, config: AllocationConfig = AllocationConfig()):
        self.thrusters = t = thrusters
        self.config = config
        self.kinds = t.kind_list
        ranges = [t.thrust_range(i) for i in range(t.count)]
        self.low = [lo for lo, _ in ranges]
        self.high = [hi for _, hi in ranges]
        self.rows = (0, 2, 1) if t.azimuths else (0, 2)  # surge, yaw (and sway)
        self.vars = []  # (thruster, generalised force per unit of the variable)
        for i, (kind, col) in enumerate(zip(self.kinds, t.columns())):
            if kind == 'azimuth':
                self.vars += [(i, (1.0, 0.0, -t.y[i])), (i, (0.0, 1.0, t.x[i]))]
            elif kind == 'rudder':
                k = 1.0 - t.thrust_deduction[i]
                self.vars.append((i, (k, 0.0, -t.y[i] * k)))
            else:
                self.vars.append((i, col))
        self.pinv = _pseudo_inverse([[c[j] for _, c in self.vars] for j in self.rows])
        self.rest = [t.angle[i] if kind != 'rudder' else 0.0
                     for i, kind in enumerate(self.kinds)]
        self.last = [0.0] * t.count  # the thrusts allocated last: the races' when none given

    def allocate(self, tau_u: float, tau_r: float, velocity=(0.0, 0.0, 0.0), thrusts=None,
                 angles=None) -> SteeredAllocation:
        """Return thrusts and angles for (tau_u [N], tau_r [N m]) and the wrench they make.

        velocity: the ship's (u, v, r) through the water [m/s, m/s, rad/s] (the rudders'
        inflow); thrusts: each propeller's thrust now [N] (default: the last allocated);
        angles: each thruster's angle now [rad] (default: none, the allocated ones count).
        """
        t = self.thrusters
        thrusts = list(self.last if thrusts is None else thrusts)
        now = list(self.rest if angles is None else angles)
        set_angles = list(now)
        flows = {i: rudder.inflow(t, i, *velocity, thrusts[i]) for i in t.rudders}
        offset = [0.0, 0.0, 0.0]  # the rudders' surge, sway and yaw
        saturated = False
        if flows:
            total = sum(f.gain for f in flows.values())
            for i, flow in flows.items():
                share = tau_r * flow.gain / total if total else 0.0
                delta = rudder.angle_for(t, i, flow, share, now[i])
                set_angles[i] = delta
                saturated = saturated or delta in (t.angle_min[i], t.angle_max[i])
                made = rudder.forces(t, i, flow, delta, 0.0)
                offset = [a + b for a, b in zip(offset, made)]
        f, scaled = self._fitted(tau_u, tau_r, offset)
        saturated = saturated or scaled
        out = [0.0] * t.count
        k = 0
        for i, kind in enumerate(self.kinds):
            if kind == 'azimuth':
                fx, fy = f[k], f[k + 1]
                k += 2
                set_angles[i], thrust, clipped = self._direction(i, fx, fy, now[i])
                if angles is not None:  # the component along where it points now
                    thrust = fx * math.cos(now[i]) + fy * math.sin(now[i])
                saturated = saturated or clipped
            else:
                thrust = f[k]
                k += 1
            out[i] = min(max(thrust, self.low[i]), self.high[i])
        self.last = out
        use = set_angles if angles is None else now
        surge, sway, yaw = self.wrench(out, use, velocity, flows)
        return SteeredAllocation(tuple(out), tuple(set_angles), surge, sway, yaw, saturated)

    def wrench(self, thrusts, angles, velocity, flows=None) -> tuple:
        """Return (surge, sway, yaw) that thrusts [N] at angles [rad] make at velocity.

        flows: the rudders' inflows (default: at velocity and these thrusts).
        """
        t = self.thrusters
        total = [0.0, 0.0, 0.0]
        for i, kind in enumerate(self.kinds):
            if kind == 'rudder':
                flow = (flows or {}).get(i) or rudder.inflow(t, i, *velocity, thrusts[i])
                made = rudder.forces(t, i, flow, angles[i], thrusts[i])
            else:
                a = angles[i] if kind == 'azimuth' else t.angle[i]
                c, s = math.cos(a), math.sin(a)
                made = (c * thrusts[i], s * thrusts[i], (t.x[i] * s - t.y[i] * c) * thrusts[i])
            total = [a + b for a, b in zip(total, made)]
        return tuple(total)

    def _solve(self, demand) -> list:
        """Return the variables of least norm for the (surge, sway, yaw) demand."""
        d = [demand[j] for j in self.rows]
        return [sum(p * x for p, x in zip(row, d)) for row in self.pinv]

    def _fits(self, f) -> bool:
        k = 0
        for i, kind in enumerate(self.kinds):
            if kind == 'azimuth':
                if math.hypot(f[k], f[k + 1]) > max(self.high[i], -self.low[i]) + TOLERANCE:
                    return False
                k += 2
            else:
                if not self.low[i] - TOLERANCE <= f[k] <= self.high[i] + TOLERANCE:
                    return False
                k += 1
        return True

    def _fitted(self, tau_u: float, tau_r: float, offset) -> tuple:
        """Return (variables, saturated): the demand less the rudders', scaled to fit."""
        base = [-offset[0], -offset[1], -offset[2]]
        surge, yaw = [tau_u, 0.0, 0.0], [0.0, 0.0, tau_r]
        full = [b + s + y for b, s, y in zip(base, surge, yaw)]
        f = self._solve(full)
        if self._fits(f):
            return f, False
        priority = self.config.priority
        if priority == 'weighted':
            kept, cut = [0.0, 0.0, 0.0], full
        else:
            kept_part, cut = (surge, yaw) if priority == 'surge_first' else (yaw, surge)
            kept = [b + k for b, k in zip(base, kept_part)]
            if not self._fits(self._solve(kept)):
                kept, cut = [0.0, 0.0, 0.0], kept
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if self._fits(self._solve([k + mid * c for k, c in zip(kept, cut)])):
                lo = mid
            else:
                hi = mid
        return self._solve([k + lo * c for k, c in zip(kept, cut)]), True

    def _direction(self, i: int, fx: float, fy: float, now: float) -> tuple:
        """Return (angle, thrust, clipped) of azimuth i for the force (fx, fy)."""
        t = self.thrusters
        lo, hi = t.angle_min[i], t.angle_max[i]
        magnitude = math.hypot(fx, fy)
        if magnitude < 1e-12:
            return now, 0.0, False
        a = math.atan2(fy, fx)
        options = [(a, magnitude)]
        if self.low[i] < 0.0:  # it pushes astern too: the reverse direction
            options.append((a + math.pi, -magnitude))
        candidates = []
        for angle, thrust in options:
            short = not self.low[i] - TOLERANCE <= thrust <= self.high[i] + TOLERANCE
            for turn in (-2.0, 0.0, 2.0):
                b = angle + turn * math.pi
                if lo - 1e-12 <= b <= hi + 1e-12:
                    candidates.append((short, abs(b - now), b, thrust))
        if candidates:  # one that makes the thrust, the nearest; else the nearest
            short, _, angle, thrust = min(candidates)
            return angle, thrust, short
        clipped = min((min(max(b + turn * math.pi, lo), hi) for b, _ in options
                       for turn in (-2.0, 0.0, 2.0)),
                      key=lambda c: -(fx * math.cos(c) + fy * math.sin(c)))
        return clipped, fx * math.cos(clipped) + fy * math.sin(clipped), True


def slewed(thrusters: Thrusters, now, goals, dt: float) -> list:
    """Return the angles [rad] after dt [s] of turning from now towards goals.

    Each azimuth's and rudder's angle moves straight towards its goal (clipped to its range)
    at most ``slew_rate`` dt (no limit at 0); a fixed thruster's stays. The plant's angles
    (ship_plant.thruster_dynamics) and the allocator node's estimate of them.
    """
    t = thrusters
    out = list(now)
    for i in t.steered:
        a = min(max(goals[i], t.angle_min[i]), t.angle_max[i])
        if t.slew_rate[i] > 0.0:
            step = t.slew_rate[i] * dt
            a = min(max(a, now[i] - step), now[i] + step)
        out[i] = a
    return out


def _pseudo_inverse(rows: list) -> list:
    """Return the Moore-Penrose pseudo-inverse (n x k) of the k x n matrix rows (k <= 3).

    B+ = B^T (B B^T)+, the symmetric k x k B B^T inverted on its eigenvectors (Jacobi
    rotations) whose eigenvalues are above 1e-12 of the largest: a row no column reaches
    (or one in line with the others) gets no thrust.
    """
    k, n = len(rows), len(rows[0]) if rows else 0
    g = [[_dot(a, b) for b in rows] for a in rows]
    values, vectors = _eigen(g)
    top = max([abs(v) for v in values] + [0.0])
    g_plus = [[sum(vectors[a][m] * vectors[b][m] / values[m] for m in range(k)
                   if values[m] > 1e-12 * top) for b in range(k)] for a in range(k)]
    return [[sum(rows[a][j] * g_plus[a][b] for a in range(k)) for b in range(k)]
            for j in range(n)]


def _eigen(a: list) -> tuple:
    """Return (eigenvalues, eigenvectors as columns) of a small symmetric matrix (Jacobi)."""
    n = len(a)
    a = [row[:] for row in a]
    v = [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    for _ in range(100):
        off = sum(a[i][j] ** 2 for i in range(n) for j in range(n) if i != j)
        if off <= 1e-30 * max(sum(a[i][i] ** 2 for i in range(n)), 1e-300):
            break
        for p in range(n):
            for q in range(p + 1, n):
                if a[p][q] == 0.0:
                    continue
                theta = 0.5 * math.atan2(2.0 * a[p][q], a[q][q] - a[p][p])
                c, s = math.cos(theta), math.sin(theta)
                for m in range(n):  # A <- A J
                    amp, amq = a[m][p], a[m][q]
                    a[m][p], a[m][q] = c * amp - s * amq, s * amp + c * amq
                for m in range(n):  # A <- J^T A
                    apm, aqm = a[p][m], a[q][m]
                    a[p][m], a[q][m] = c * apm - s * aqm, s * apm + c * aqm
                for m in range(n):
                    vmp, vmq = v[m][p], v[m][q]
                    v[m][p], v[m][q] = c * vmp - s * vmq, s * vmp + c * vmq
    return [a[i][i] for i in range(n)], v
