"""Campaign specs: a base scenario, a grid and seeded random draws of its fields, bounds.

A spec is YAML::

    name: robustness               # campaign name (letters, digits, - and _)
    scenario: paper                # built-in, YAML file, or a mapping (may use base:)
    grid:                          # optional: every combination of these values
      gains.k: [0.015, 0.03, 0.06]
    random:                        # optional: n seeded draws (per grid point)
      n: 100
      seed: 1
      fields:
        disturbance.current.speed: {uniform: [0.0, 0.1]}
        mismatch.m11: {uniform: [-20, 20]}
        gains.derivative: {choice: [exact, printed]}
    steady_after: 100              # start of the window the verdict judges [s]
    bounds: {position_m: 0.1, heading_rad: 0.05}
    lost_m: 2.5                    # a bounded error beyond this: the path is lost [m]

The grid (or a random choice) may name ``vessel`` (a vessel of the library or a vessel file):
each run then sails that vessel, with the hull, nominal model, limits, thrusters and
allocation it brings, and its tuned robust-law gains for every gain the base scenario leaves
at its default; the run's other fields are set on top. The thrusters' per-thruster fields
take a number for every thruster (``thrusters.time_constant: {uniform: [0.05, 0.5]}``), and
``thrusters.astern_ratio`` sets each thruster's astern coefficient to that share of its
ahead one.

The grid (or a random choice) may also name ``controller``: which controller runs, as
run_sil.py's ``--controller`` takes it (``paper``, the project's node with the scenario's
law, or the command line of a controller of another project); a campaign so compares
controllers on the same scenarios. The scenario's own ``controller`` mapping (``law``,
``robust``) is set with dotted fields as any other (``controller.law``).

The grid (or a random choice) may name ``plant`` too: ``sim``, the project's simulated plant
(the default), or the command line of a simulator of another project, run as run_sil.py's
``--plant CMD --plant-clock sim`` (docs/plant_interface.md); a campaign so runs the same
scenarios against another simulator. The offline engine refuses a spec that names one.

:func:`load_spec` validates it (one :class:`SpecError` naming the key and the fix) and
:func:`expand` turns it into the list of runs: run i gets the base scenario with its
overrides and ``seed = scenario seed + i`` (every random process of the run).
"""

import itertools
import json
import math
from pathlib import Path
import random

from ship_core.config import ConfigError

DISTRIBUTIONS = ('uniform', 'loguniform', 'normal', 'choice')
BOUNDS = {'position_m': 0.1, 'heading_rad': 0.05}  # the verdict's bounds and their defaults
#: The field of a grid or a random choice that picks the controller, not a scenario field.
CONTROLLER = 'controller'
#: The field that picks the plant: sim, or a simulator of another project's command line.
PLANT = 'plant'
#: The field that picks the vessel, set before the others (they may be its thrusters').
VESSEL = 'vessel'
#: What a vessel brings to a scenario (ship_sil.scenario.vessel_defaults).
VESSEL_KEYS = ('hull', 'model', 'limits', 'thrusters', 'allocation')
#: A derived field: every thruster's k_astern = this x its k_ahead.
ASTERN_RATIO = 'thrusters.astern_ratio'
#: Longest campaign name: run i's scenario is named <name>_<i:04d> (ship_sil.scenario.NAME_MAX
#: is 64), with room for ids up to 7 digits.
NAME_MAX = 56


class SpecError(ConfigError):
    """A bad campaign spec or option; the message names the key and the fix."""


def _set(data: dict, dotted: str, value) -> None:
    from ship_sil.scenario import set_field
    try:
        set_field(data, dotted, value)
    except ConfigError as exc:
        raise SpecError(str(exc)) from None


def _set_vessel(data: dict, vessel) -> None:
    """Make data sail another vessel: drop what its vessel brought, take what this one does."""
    from ship_controller.robust import RobustGains
    from ship_core.config import to_dict
    from ship_sil.scenario import vessel_defaults
    if not isinstance(vessel, str) or not vessel:
        raise SpecError(f'{VESSEL}: expected a vessel of the library or a vessel file, got '
                        f'{vessel!r}')
    for key in VESSEL_KEYS:
        data.pop(key, None)
    robust = (data.get('controller') or {}).get('robust')
    if isinstance(robust, dict):  # the gains left at their defaults take the vessel's
        default = to_dict(RobustGains())
        data['controller']['robust'] = {k: v for k, v in robust.items() if default.get(k) != v}
    data[VESSEL] = vessel
    try:
        data.update(vessel_defaults(data, ''))
    except ConfigError as exc:
        raise SpecError(str(exc)) from None


def _set_actuator(data: dict, field: str, value) -> bool:
    """Set a per-thruster field from one number, or the astern ratio; False: not one."""
    thrusters = data.get('thrusters')
    if not field.startswith('thrusters.') or not isinstance(thrusters, dict):
        return False
    leaf = field.split('.', 1)[1]
    if field != ASTERN_RATIO and not (isinstance(thrusters.get(leaf), list)
                                      and isinstance(value, (int, float))
                                      and not isinstance(value, bool)):
        return False
    if not thrusters.get('k_ahead'):
        raise SpecError(f"{field}: the scenario's vessel has no thrusters")
    if field == ASTERN_RATIO:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise SpecError(f'{field}: expected a number > 0 (k_astern / k_ahead), got '
                            f'{value!r}')
        thrusters['k_astern'] = [value * k for k in thrusters['k_ahead']]
    else:
        thrusters[leaf] = [value] * len(thrusters['k_ahead'])
    return True


def _draw(rng: random.Random, field: str, dist):
    if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
        raise SpecError(f'random.fields.{field}: expected one of {{uniform: [lo, hi]}}, '
                        f'{{loguniform: [lo, hi]}}, {{normal: [mean, sd]}}, {{choice: [...]}}')
    kind, args = next(iter(dist.items()))
    if kind == 'choice':
        if not isinstance(args, list) or not args:
            raise SpecError(f'random.fields.{field}.choice: expected a non-empty list')
        return args[rng.randrange(len(args))]
    if not (isinstance(args, list) and len(args) == 2
            and all(isinstance(a, (int, float)) for a in args)):
        raise SpecError(f'random.fields.{field}.{kind}: expected two numbers')
    a, b = float(args[0]), float(args[1])
    if kind == 'uniform':
        return a + (b - a) * rng.random()
    if kind == 'loguniform':
        if not 0 < a < b:
            raise SpecError(f'random.fields.{field}.loguniform: needs 0 < lo < hi')
        return math.exp(math.log(a) + (math.log(b) - math.log(a)) * rng.random())
    return rng.gauss(a, b)


def load_spec(path: Path) -> dict:
    """Read and check a campaign spec; return it with defaults filled in."""
    from ship_sil.scenario import load_yaml_file
    try:
        spec = load_yaml_file(path, 'campaign spec')
    except ConfigError as exc:
        raise SpecError(str(exc)) from None
    if not isinstance(spec, dict):
        raise SpecError(f'{path}: expected a mapping with name, scenario, grid and/or random')
    known = {'name', 'scenario', 'grid', 'random', 'steady_after', 'bounds', 'lost_m'}
    unknown = sorted(str(k) for k in set(spec) - known)
    if unknown:
        raise SpecError(f'{path}: {unknown[0]}: unknown key; allowed: {", ".join(sorted(known))}')
    spec.setdefault('name', Path(path).stem)
    spec.setdefault('scenario', 'paper')
    spec.setdefault('grid', {})
    spec.setdefault('random', None)
    spec.setdefault('steady_after', 100.0)
    spec.setdefault('bounds', {})
    if not isinstance(spec['bounds'], dict) or not set(spec['bounds']) <= set(BOUNDS):
        raise SpecError(f'bounds: expected a mapping of {" and/or ".join(BOUNDS)} to numbers, '
                        f'e.g. {{position_m: 0.1, heading_rad: 0.05}}; got {spec["bounds"]!r}')
    spec['bounds'] = {**BOUNDS, **spec['bounds']}
    spec.setdefault('lost_m', 2.5)
    for key, value, unit in (('steady_after', spec['steady_after'], 's'),
                             ('lost_m', spec['lost_m'], 'm'),
                             *((f'bounds.{k}', v, k.rsplit('_', 1)[1])
                               for k, v in spec['bounds'].items())):
        positive = key != 'steady_after'
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value < 0 or (positive and value == 0):
            raise SpecError(f'{key}: expected a number {">" if positive else ">="} 0 (in {unit}), '
                            f'got {value!r}')
    name = str(spec['name'])
    if not name or len(name) > NAME_MAX or not all(c.isalnum() or c in '-_' for c in name):
        shown = repr(name) if len(name) <= NAME_MAX else f'{name[:20]!r}... ({len(name)} long)'
        raise SpecError(f'name: use letters, digits, "-" and "_" only, 1 to {NAME_MAX} of them '
                        f'(run names add _<run id>), got {shown}')
    if not isinstance(spec['grid'], dict) or not all(
            isinstance(v, list) and v for v in spec['grid'].values()):
        raise SpecError('grid: expected a mapping of scenario fields to non-empty lists')
    for key in spec['grid']:
        if not isinstance(key, str):
            raise SpecError(f'grid: {key!r}: not a scenario field; name one like gains.k')
    r = spec['random']
    if r is not None and (not isinstance(r, dict) or not isinstance(r.get('n'), int)
                          or isinstance(r['n'], bool) or r['n'] < 1
                          or not isinstance(r.get('fields', {}), dict)):
        raise SpecError('random: expected {n: <int >= 1>, seed: <int>, fields: {...}}')
    if r is not None:
        unknown = sorted(str(k) for k in set(r) - {'n', 'seed', 'fields'})
        if unknown:
            raise SpecError(f'random.{unknown[0]}: unknown key; allowed: fields, n, seed')
        seed = r.get('seed', 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise SpecError(f'random.seed: expected an integer, got {seed!r}')
        for key in r.get('fields') or {}:
            if not isinstance(key, str):
                raise SpecError(f'random.fields: {key!r}: not a scenario field; name one like '
                                f'gains.k')
    return spec


def base_scenario(spec: dict, spec_dir: Path) -> dict:
    """Return the spec's base scenario as plain data.

    A route's ``duration: auto`` stays ``auto``, so that each run ends with its own route
    (a run of another speed or radius stops at the last waypoint at another time).
    """
    from ship_sil.scenario import BUILTIN, load_scenario, load_yaml_file, scenario_from_dict
    s = spec['scenario']
    if not isinstance(s, (str, dict)) or not s:
        raise SpecError(f'scenario: expected a built-in name, a YAML file or a mapping of '
                        f'scenario keys, got {s!r}')
    if isinstance(s, dict):
        out, raw = scenario_from_dict(s, 'scenario.').to_dict(), s
    else:
        if s not in BUILTIN and not Path(s).is_absolute():
            s = str(spec_dir / s)
        out = load_scenario(s).to_dict()
        raw = {} if s in BUILTIN else load_yaml_file(Path(s), 'scenario file')
    if isinstance(raw, dict) and raw.get('duration') == 'auto':
        out['duration'] = 'auto'
    return out


def expand(spec: dict, spec_dir: Path) -> list:
    """Return the runs of a spec: [{'id', 'overrides', 'scenario' (plain data)}].

    Every run's scenario is validated here, so a bad value stops the campaign before any run.
    """
    from ship_sil.scenario import scenario_from_dict
    base = base_scenario(spec, spec_dir)
    grid_fields = list(spec['grid'])
    points = [dict(zip(grid_fields, values))
              for values in itertools.product(*spec['grid'].values())] or [{}]
    r = spec['random']
    draws = [{}]
    if r is not None:
        rng = random.Random(r.get('seed', 0))
        fields = r.get('fields', {})
        draws = [{f: _draw(rng, f, d) for f, d in fields.items()} for _ in range(r['n'])]
    runs = []
    for point in points:
        for draw in draws:
            i = len(runs)
            overrides = {**point, **draw}
            data = json.loads(json.dumps(base))
            controller = overrides.get(CONTROLLER, 'paper')
            if not isinstance(controller, str) or not controller.strip():
                raise SpecError(f'{CONTROLLER}: expected paper or a command line (run_sil.py '
                                f'--controller), got {controller!r}')
            plant = overrides.get(PLANT, 'sim')
            if not isinstance(plant, str) or not plant.strip() or plant == 'external':
                raise SpecError(f'{PLANT}: expected sim or the command line of a simulator '
                                f'(run_sil.py --plant CMD --plant-clock sim), got {plant!r}')
            if VESSEL in overrides:
                _set_vessel(data, overrides[VESSEL])
            for field, value in overrides.items():
                if field not in (CONTROLLER, PLANT, VESSEL) and \
                        not _set_actuator(data, field, value):
                    _set(data, field, value)
            data['seed'] = int(base.get('seed', 0)) + i
            data['name'] = f'{spec["name"]}_{i:04d}'
            try:
                scenario = scenario_from_dict(data)
            except ConfigError as exc:
                raise SpecError(f'run {i} ({describe(overrides)}): {exc}') from None
            last = (scenario.steps - 1) * scenario.period  # the time of the last sample
            if spec['steady_after'] > last + 1e-9:
                which = f'run {i} ({describe(overrides)}) lasts' if 'duration' in overrides \
                    else 'the runs last'
                raise SpecError(f'steady_after: {spec["steady_after"]:g} s leaves the verdict '
                                f'no sample to judge: {which} {scenario.duration:g} s (the last '
                                f'sample at {last:g} s); make it smaller than the duration')
            runs.append({'id': f'{i:04d}', 'overrides': overrides,
                         'scenario': scenario.to_dict(), 'controller': controller,
                         'plant': plant})
    return runs


def describe(overrides: dict) -> str:
    return ', '.join(f'{k}={v:.4g}' if isinstance(v, float) else f'{k}={v}'
                     for k, v in overrides.items()) or 'base scenario'
