"""Thrusters: where they push, how hard for a propeller speed, and how fast they follow.

One record, :class:`Thrusters`, lists a vessel's fixed thrusters as arrays (one entry per
thruster, the shape of ROS double-array parameters): position (x ahead, y to port) in
base_link, the direction of the thrust, and per thruster

* a thrust curve on the actuator's input n (a propeller speed in rad/s, rpm, or a
  normalised command): T = k_ahead n |n| for n >= 0, k_astern n |n| for n < 0, the usual
  quadratic law with different coefficients ahead and astern (Fossen 2021, ch. 9);
* the input's range [n_min, n_max] and a deadband: an input below ``deadband`` in
  magnitude does not turn the propeller (an ESC's dead zone);
* the propeller's first-order lag (``time_constant``) and its fastest change
  (``rate_max``; 0: no limit).

Each thruster's force acts at (x, y) along (cos angle, sin angle), so its generalised force
per newton is (cos a, sin a, x sin a - y cos a) in (surge, sway, yaw): :meth:`columns`.

Besides fixed thrusters, ``kinds`` (one per thruster; empty: all fixed) names two more:

* ``azimuth``: the thrust's direction is a state, ``angle`` at rest, within
  [``angle_min``, ``angle_max``], turned at most ``slew_rate`` rad/s;
* ``rudder``: a propeller pointing ahead with a rudder behind it at (x, y); the rudder angle
  is a state within [``angle_min``, ``angle_max``] (0 at rest, > 0 turns the ship to port)
  turned at most ``slew_rate``, and the rudder's force comes from the water flowing over it
  (``ship_core.rudder``: the MMG model's rudder and its inflow, with the fields ``rudder_*``,
  ``propeller_diameter``, ``wake_fraction``, ``thrust_deduction``, ``race_factor``,
  ``straightening`` and ``water_density``).

The fields of the new kinds are empty for a vessel of fixed thrusters only, and are then
left out of :meth:`to_dict` (a resolved scenario of such a vessel has no key of them).
"""

from dataclasses import dataclass
import math

from ship_core.config import ConfigError, param, to_dict, validate

#: The fields that hold one value per thruster.
PER_THRUSTER = ('x', 'y', 'angle', 'k_ahead', 'k_astern', 'n_max', 'n_min', 'deadband',
                'time_constant', 'rate_max')
#: The kinds of thruster.
KINDS = ('fixed', 'azimuth', 'rudder')
#: The per-thruster fields of the steered kinds (azimuth and rudder): empty without one.
PER_STEERED = ('angle_min', 'angle_max', 'slew_rate')
#: The per-thruster fields of the rudder kind (0 for the other kinds): empty without one,
#: each with (rule, test) for a rudder.
PER_RUDDER = {
    'rudder_area': ('> 0', lambda v: v > 0.0),
    'rudder_span': ('> 0', lambda v: v > 0.0),
    'rudder_lift_slope': ('> 0', lambda v: v > 0.0),
    'propeller_diameter': ('> 0', lambda v: v > 0.0),
    'wake_fraction': ('>= 0 and < 1', lambda v: 0.0 <= v < 1.0),
    'thrust_deduction': ('>= 0 and < 1', lambda v: 0.0 <= v < 1.0),
    'rudder_wake_ratio': ('> 0', lambda v: v > 0.0),
    'race_factor': ('>= 0 and <= 1', lambda v: 0.0 <= v <= 1.0),
    'rudder_drag_deduction': ('>= 0 and < 1', lambda v: 0.0 <= v < 1.0),
    'rudder_hull_factor': ('>= 0', lambda v: v >= 0.0),
    'rudder_hull_x': ('any finite value', lambda v: True),
    'straightening': ('>= 0', lambda v: v >= 0.0),
    'rudder_inflow_lever': ('any finite value', lambda v: True),
}


@dataclass(frozen=True)
class Thrusters:
    """A vessel's fixed thrusters (none by default: the wrench acts as commanded)."""

    names: str = param('', 'comma-separated names of the thrusters (empty: none, the wrench '
                       'acts as commanded)')
    x: tuple = param((), 'position of each thruster ahead of the origin', 'm')
    y: tuple = param((), 'position of each thruster to port of the origin', 'm')
    angle: tuple = param((), 'direction of each thrust, from +x towards +y', 'rad')
    k_ahead: tuple = param((), 'thrust coefficient ahead, T = k n|n| for n >= 0',
                           'N per input^2')
    k_astern: tuple = param((), 'thrust coefficient astern, T = k n|n| for n < 0',
                            'N per input^2')
    n_max: tuple = param((), 'largest input (ahead)', 'input')
    n_min: tuple = param((), 'smallest input (astern, <= 0)', 'input')
    deadband: tuple = param((), 'an input below this magnitude makes no thrust', 'input')
    time_constant: tuple = param((), 'first-order lag of the propeller (0: none)', 's')
    rate_max: tuple = param((), 'fastest change of the input (0: no limit)', 'input/s')
    input_unit: str = param('rad/s', 'unit of the input n (a propeller speed, or 1 for a '
                            'normalised command)', choices=('rad/s', 'rpm', '1'))
    kinds: str = param('', 'comma-separated kind of each thruster: fixed, azimuth (its '
                       'direction is steered) or rudder (a propeller with a rudder behind '
                       'it); empty: all fixed')
    angle_min: tuple = param((), 'azimuth: smallest direction of the thrust; rudder: smallest '
                             'rudder angle (0 for fixed; empty: no azimuth nor rudder)', 'rad')
    angle_max: tuple = param((), 'azimuth: largest direction of the thrust; rudder: largest '
                             'rudder angle (0 for fixed; empty: no azimuth nor rudder)', 'rad')
    slew_rate: tuple = param((), 'azimuth and rudder: fastest turn of the angle (0: no limit)',
                             'rad/s')
    rudder_area: tuple = param((), 'rudder: its lateral area A_R (0 for the other kinds)',
                               'm^2')
    rudder_span: tuple = param((), 'rudder: its span H_R (the propeller covers D / H_R of it)',
                               'm')
    rudder_lift_slope: tuple = param((), 'rudder: slope f_alpha of its normal force '
                                     'coefficient, F_N = rho/2 A_R U_R^2 f_alpha sin(alpha_R)',
                                     '1/rad')
    propeller_diameter: tuple = param((), 'rudder: diameter D_P of the propeller ahead of it',
                                      'm')
    wake_fraction: tuple = param((), 'rudder: wake fraction w_P at the propeller, u_P = (1 - '
                                 'w_P) u', '1')
    thrust_deduction: tuple = param((), 'rudder: thrust deduction t_P of the propeller, surge '
                                    'force (1 - t_P) T', '1')
    rudder_wake_ratio: tuple = param((), 'rudder: epsilon = (1 - w_R) / (1 - w_P), the wake '
                                     'at the rudder over the wake at the propeller', '1')
    race_factor: tuple = param((), 'rudder: kappa, how far the propeller race has sped up at '
                               'the rudder (0: not at all, 1: fully)', '1')
    rudder_drag_deduction: tuple = param((), 'rudder: steering resistance deduction t_R, '
                                         'X_R = -(1 - t_R) F_N sin(delta)', '1')
    rudder_hull_factor: tuple = param((), 'rudder: a_H, the lateral force the rudder induces '
                                      'on the hull over its own', '1')
    rudder_hull_x: tuple = param((), 'rudder: x_H, where that induced hull force acts', 'm')
    straightening: tuple = param((), 'rudder: flow straightening gamma_R of the lateral '
                                 'inflow, v_R = -gamma_R (v + l_R r)', '1')
    rudder_inflow_lever: tuple = param((), 'rudder: l_R, the effective x of the rudder in the '
                                       'lateral inflow', 'm')
    water_density: float = param(1025.0, 'rudder: density of the water', 'kg/m^3', gt=0.0)

    def __post_init__(self):
        validate(self)
        names = self.name_list
        if len(set(names)) != len(names) or any(
                not n or not all(c.isalnum() or c == '_' for c in n) for n in names):
            raise ConfigError(f'names: give distinct names of letters, digits and "_", '
                              f'separated by commas, got {self.names!r}')
        for field in PER_THRUSTER:
            if len(getattr(self, field)) != len(names):
                raise ConfigError(f'{field}: give one value per thruster ({len(names)}: '
                                  f'{self.names or "none"}), got {len(getattr(self, field))}')
        for i, name in enumerate(names):
            for field, ok, rule in (('k_ahead', self.k_ahead[i] > 0.0, '> 0'),
                                    ('k_astern', self.k_astern[i] > 0.0, '> 0'),
                                    ('n_max', self.n_max[i] > 0.0, '> 0'),
                                    ('n_min', self.n_min[i] <= 0.0, '<= 0'),
                                    ('deadband', 0.0 <= self.deadband[i] < self.n_max[i],
                                     '>= 0 and below n_max'),
                                    ('time_constant', self.time_constant[i] >= 0.0, '>= 0'),
                                    ('rate_max', self.rate_max[i] >= 0.0, '>= 0')):
                if not ok:
                    raise ConfigError(f'{field}[{i}] ({name}): must be {rule}, got '
                                      f'{getattr(self, field)[i]!r}')
        self._check_kinds(names)

    def _check_kinds(self, names: list) -> None:
        """Refuse a bad kind, or a bad field of an azimuth or a rudder, in one line."""
        kinds = self.kind_list
        if self.kinds.strip() and (len(kinds) != len(names) or any(k not in KINDS
                                                                   for k in kinds)):
            raise ConfigError(f'kinds: give one of {", ".join(KINDS)} per thruster '
                              f'({len(names)}: {self.names or "none"}), separated by commas, '
                              f'got {self.kinds!r}')
        for fields, needed in ((PER_STEERED, self.steered), (tuple(PER_RUDDER), self.rudders)):
            for field in fields:
                n = len(getattr(self, field))
                if (needed or n) and n != len(names):
                    raise ConfigError(f'{field}: give one value per thruster ({len(names)}: '
                                      f'{self.names}; 0 where it does not apply), got {n}')
        for i in self.steered:
            lo, hi, name = self.angle_min[i], self.angle_max[i], names[i]
            rest = self.angle[i] if kinds[i] == 'azimuth' else 0.0
            if not (-2.0 * math.pi <= lo <= rest <= hi <= 2.0 * math.pi):
                raise ConfigError(f'angle_min[{i}], angle_max[{i}] ({name}): give '
                                  f'-2 pi <= angle_min <= {rest:g} <= angle_max <= 2 pi '
                                  f'(the {kinds[i]} at rest: '
                                  f'{"its angle" if kinds[i] == "azimuth" else "0"}), got '
                                  f'{lo!r} and {hi!r}')
            if self.slew_rate[i] < 0.0:
                raise ConfigError(f'slew_rate[{i}] ({name}): must be >= 0 (0: no limit), '
                                  f'got {self.slew_rate[i]!r}')
        for i in self.rudders:
            if self.angle[i] != 0.0:
                raise ConfigError(f'angle[{i}] ({names[i]}): a propeller with a rudder points '
                                  f'ahead, give 0, got {self.angle[i]!r}')
            for field, (rule, ok) in PER_RUDDER.items():
                if not ok(getattr(self, field)[i]):
                    raise ConfigError(f'{field}[{i}] ({names[i]}): must be {rule} for a '
                                      f'rudder, got {getattr(self, field)[i]!r}')
            if self.propeller_diameter[i] > self.rudder_span[i]:
                raise ConfigError(f'propeller_diameter[{i}] ({names[i]}): must be <= '
                                  f'rudder_span ({self.rudder_span[i]:g} m: the race of a '
                                  f'wider propeller misses the rudder), got '
                                  f'{self.propeller_diameter[i]!r}')

    @property
    def kind_list(self) -> list:
        """Return each thruster's kind (all fixed when ``kinds`` is empty)."""
        if not self.kinds.strip():
            return ['fixed'] * len(self.name_list)
        return [k.strip() for k in self.kinds.split(',')]

    @property
    def steered(self) -> list:
        """Return the indices of the azimuths and the rudders."""
        return [i for i, k in enumerate(self.kind_list) if k != 'fixed']

    @property
    def azimuths(self) -> list:
        """Return the indices of the azimuthing thrusters."""
        return [i for i, k in enumerate(self.kind_list) if k == 'azimuth']

    @property
    def rudders(self) -> list:
        """Return the indices of the propellers with a rudder."""
        return [i for i, k in enumerate(self.kind_list) if k == 'rudder']

    @property
    def all_fixed(self) -> bool:
        """Tell whether every thruster is fixed (the allocation of allocation.Allocator)."""
        return not self.steered

    def to_dict(self) -> dict:
        """Return the record as plain data, without the new kinds' fields when all are fixed."""
        out = to_dict(self)
        if self.all_fixed and not self.kinds.strip():
            for key in ('kinds', *PER_STEERED, *PER_RUDDER):
                if not out[key]:
                    del out[key]
            if self.water_density == Thrusters.water_density:
                del out['water_density']
        return out

    @property
    def name_list(self) -> list:
        """Return the thrusters' names."""
        return [n.strip() for n in self.names.split(',')] if self.names.strip() else []

    @property
    def joint_names(self) -> list:
        """Return the entries of thrusters/setpoint and thrusters/state (JointState).

        Each thruster, then ``<name>/angle`` of each azimuth and rudder.
        """
        names = self.name_list
        return names + [f'{names[i]}/angle' for i in self.steered]

    @property
    def count(self) -> int:
        """Return the number of thrusters."""
        return len(self.x)

    def columns(self) -> list:
        """Return each thruster's (surge, sway, yaw) force per newton of its thrust."""
        return [(math.cos(a), math.sin(a), x * math.sin(a) - y * math.cos(a))
                for x, y, a in zip(self.x, self.y, self.angle)]

    def thrust(self, i: int, n: float) -> float:
        """Return thruster i's thrust [N] at input n (its curve; no thrust in the deadband)."""
        if abs(n) < self.deadband[i]:
            return 0.0
        k = self.k_ahead[i] if n >= 0.0 else self.k_astern[i]
        return k * n * abs(n)

    def thrust_range(self, i: int) -> tuple:
        """Return (least, largest) thrust [N] of thruster i over its input range."""
        return self.thrust(i, self.n_min[i]), self.thrust(i, self.n_max[i])

    def input_for(self, i: int, thrust: float) -> float:
        """Return the input that makes thrust [N] on thruster i (the inverse curve, clipped).

        A thrust that needs an input inside the deadband is made at the deadband's edge's
        input of that sign only if it is at least that thrust; else the input is 0.
        """
        k = self.k_ahead[i] if thrust >= 0.0 else self.k_astern[i]
        n = math.copysign(math.sqrt(abs(thrust) / k), thrust)
        n = min(max(n, self.n_min[i]), self.n_max[i])
        return 0.0 if abs(n) < self.deadband[i] else n

    def normalised(self, i: int, n: float) -> float:
        """Return input n of thruster i as a command in [-1, 1] (n over n_max or |n_min|)."""
        if n >= 0.0:
            return n / self.n_max[i]
        return n / -self.n_min[i] if self.n_min[i] < 0.0 else 0.0
