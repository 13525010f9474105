"""Scenarios: one typed, validated description of a SIL run, loadable from YAML.

A scenario holds everything a run depends on: the ship model, the controller gains, the path
and the reference's initial velocities, the ship's initial state, the disturbances (drag,
current, wind, wave drift, forces), the actuators (limits, rate limits, delay), the
odometry's noise and dropouts, the plant's mismatch to the model, the seed of every random
process, the control rate, integration substeps and the duration. Every node of a run takes
its parameters from the same resolved scenario, and the bag stores it.

Built-in scenarios: ``paper`` (the paper's sinusoid (65), no disturbance, 450 s, 50 Hz),
``paper_drag`` (the same with the paper's drag 0.05u, 0.05v) and ``paper_short`` (60 s from
rest near the path's start, for external vessels). A YAML file may name a built-in
as ``base:`` and override any subset of keys.
"""

from dataclasses import dataclass, replace
import math
from pathlib import Path as FilePath

from ship_controller.backstepping import Gains
from ship_controller.laws import LawChoice
from ship_core.allocation import AllocationConfig
from ship_core.config import ConfigError, from_dict, param, to_dict, validate
from ship_core.limits import ActuatorLimits, MAX_POSITION, MAX_SPEED, MAX_YAW_RATE
from ship_core.manoeuvring import ManoeuvringModel
from ship_core.model import ShipParams
from ship_core.thrusters import Thrusters
from ship_planner.paths import Path, path_from_dict, PATHS, ROUTE_KINDS, Sinusoid
from ship_planner.planner import (check_duration, check_feasible, check_limits, check_turns,
                                  initial_gamma, Planner, ReferenceInitial)
from ship_plant.environment import OdometryNoise
from ship_plant.mismatch import ModelMismatch
from ship_plant.plant import Disturbance, ShipState

#: Longest scenario name: it goes into bag and file names (a campaign adds ``_<run id>``).
NAME_MAX = 64


def _check_name(name: str) -> None:
    if not name or len(name) > NAME_MAX or not all(c.isalnum() or c in '-_' for c in name):
        shown = repr(name) if len(name) <= NAME_MAX else f'{name[:20]!r}... ({len(name)} long)'
        raise ConfigError(f'name: use letters, digits, "-" and "_" only, 1 to {NAME_MAX} of '
                          f'them, got {shown}')


def _check_path_plausible(path, duration: float) -> None:
    """Refuse a path whose reference the controller would refuse (ship_core.limits).

    Sampled at check_feasible's times, after it (which refuses derivatives that overflow):
    position, speed and course rate within the bounds of a plausible state, so that a run
    is not refused sample by sample.
    """
    n = max(1000, int(duration / 0.1))
    for i in range(n + 1):
        t = duration * i / n
        x, xd, xdd, _, y, yd, ydd, _ = path.derivatives(t)
        vp = math.hypot(xd, yd)
        rate = abs(xd * ydd - yd * xdd) / (vp * vp) if vp > 0.0 else 0.0
        for what, value, bound, unit, fix in (
                ('position', max(abs(x), abs(y)), MAX_POSITION, 'm from the origin',
                 'keep it nearer the origin'),
                ('speed v_p', vp, MAX_SPEED, 'm/s', 'make it slower'),
                ('course rate', rate, MAX_YAW_RATE, 'rad/s', 'make its turns wider or slower')):
            if not value <= bound:
                raise ConfigError(f'path: its {what} reaches {value:.3g} {unit} at t = {t:.2f} '
                                  f's, beyond the plausible {bound:g} (the controller refuses '
                                  f'such a reference); {fix}')


@dataclass(frozen=True)
class Scenario:
    """A complete, validated SIL scenario."""

    name: str = param('custom', 'name of the scenario (used in bag names)')
    duration: float = param(450.0, 'simulated duration (auto on a route: until the route is '
                            'done, plus a settling margin)', 's', gt=0.0, le=1e6)
    control_rate: float = param(50.0, 'control (and odometry, reference) rate', 'Hz',
                                gt=0.0, le=1000.0)
    plant_substeps: int = param(1, 'RK4 steps of the plant per control period', ge=1, le=1000)
    planner_substeps: int = param(1, 'RK4 steps of the planner per control period',
                                  ge=1, le=1000)
    model: ShipParams = param(ShipParams(), 'ship model of the planner and controller, and of '
                              'the plant unless hull is given (or a vessel of the library or '
                              'a vessel file: its nominal model)')
    vessel: str = param('', 'the vessel of the library (vessels/<name>.yaml) or a vessel file '
                        "the hull, the nominal model and the limits came from ('': none)")
    hull: ManoeuvringModel = param(None, 'hull model of the plant (coupled mass, nonlinear '
                                   "damping); none: the model's own, eq. (4)")
    thrusters: Thrusters = param(Thrusters(), "the plant's thrusters (none: the wrench acts "
                                 'as commanded)')
    allocation: AllocationConfig = param(AllocationConfig(), 'how the plant shares the '
                                         'wrench out to its thrusters')
    gains: Gains = param(Gains(), 'gains of the paper law')
    controller: LawChoice = param(LawChoice(), 'tracking law of the controller (paper or '
                                  'robust) and the gains of the robust law')
    path: Path = param(Sinusoid(), 'reference path {kind: sinusoid|line|circle|waypoints|'
                       'survey, ...}')
    reference_initial: ReferenceInitial = param(
        ReferenceInitial(u_r=0.3, v_r=0.03), 'initial reference velocities')
    initial_state: ShipState = param(ShipState(x=0.12, y=2.5), 'initial ship state')
    disturbance: Disturbance = param(Disturbance(), 'disturbances acting on the plant')
    limits: ActuatorLimits = param(ActuatorLimits(), 'actuator limits, rate limits, delay')
    odometry: OdometryNoise = param(OdometryNoise(), 'noise and dropouts of the odometry')
    mismatch: ModelMismatch = param(ModelMismatch(), 'how the true parameters of the plant '
                                    'differ from the model, in percent')
    seed: int = param(0, 'seed of every random process of the run', ge=0, le=2 ** 31 - 1)

    def __post_init__(self):
        validate(self)
        _check_name(self.name)
        steps = self.duration * self.control_rate
        if round(steps) < 1:
            raise ConfigError(f'duration: {self.duration:g} s is shorter than one control period '
                              f'({1.0 / self.control_rate:g} s at {self.control_rate:g} Hz)')
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise ConfigError(f'duration: {self.duration:g} s is not a whole number of control '
                              f'periods at {self.control_rate:g} Hz')
        delay = self.limits.delay * self.control_rate
        if abs(delay - round(delay)) > 1e-6:
            raise ConfigError(f'limits.delay: {self.limits.delay:g} s is not a whole number of '
                              f'control periods at {self.control_rate:g} Hz')
        check_duration(self.path, self.duration)
        check_feasible(self.model, self.path, 0.0, self.duration)
        _check_path_plausible(self.path, self.duration)
        # Fails with ConfigError when the initial reference velocities contradict the path.
        initial_gamma(self.model, self.path, 0.0, self.reference_initial)
        if hasattr(self.path, 'route'):
            # A route (waypoints, survey): turns the samples follow, and a feedforward that
            # stays inside the actuators.
            check_turns(self.path, self.period)
            planner = Planner(self.model, self.path, self.period, self.planner_substeps,
                              init=self.reference_initial)
            check_limits(planner, self.steps, self.limits)

    @staticmethod
    def _parse_path(value, where):
        # (path_from_dict looks kind up in a dict: a list or mapping there is unhashable.)
        if isinstance(value, dict) and 'kind' in value and not isinstance(value['kind'], str):
            raise ConfigError(f'{where}.kind: must be one of {", ".join(PATHS)}, got '
                              f'{value["kind"]!r}')
        return path_from_dict(value, where)

    @property
    def period(self) -> float:
        """Return the control period [s]."""
        return 1.0 / self.control_rate

    @staticmethod
    def _parse_hull(value, where):
        return None if value is None else from_dict(ManoeuvringModel, value, where + '.')

    @property
    def plant_model(self) -> ShipParams:
        """Return the nominal model with the mismatch applied (the plant's without a hull)."""
        return self.mismatch.apply(self.model)

    @property
    def plant_hull(self) -> ManoeuvringModel:
        """Return the plant's true hull: the hull (or eq. (4) of the model), mismatched."""
        if self.hull is None:
            return ManoeuvringModel.of(self.plant_model)
        return self.mismatch.apply_to_hull(self.hull)

    @property
    def steps(self) -> int:
        """Return the number of control steps of the run."""
        return int(round(self.duration * self.control_rate))

    def to_dict(self) -> dict:
        """Return the resolved scenario as plain data (what the bag stores).

        Without a vessel the keys vessel and hull, and without thrusters (and a default
        allocation) thrusters and allocation, are left out (a scenario of the paper's model
        reads as it always has).
        """
        out = to_dict(self)
        if self.hull is None:
            del out['hull']
        if not self.vessel:
            del out['vessel']
        if not self.thrusters.count and self.allocation == AllocationConfig():
            del out['thrusters'], out['allocation']
        return out

    def with_(self, **changes) -> 'Scenario':
        """Return a copy with some top-level fields replaced (validated again)."""
        return replace(self, **changes)


PAPER = Scenario(name='paper')
BUILTIN = {
    'paper': PAPER,
    'paper_drag': PAPER.with_(name='paper_drag', disturbance=Disturbance(drag_u=0.05,
                                                                         drag_v=0.05)),
    # The paper's path for 60 s, starting at rest 0.5 m to the side of its start with the
    # reference's heading: a ship that waits for its reference stays where it is, so this is
    # the scenario for external vessels (the emulator's default). Offline at 50 Hz the
    # position error is below 0.1 m from 11.1 s and 0.05 m from 16.0 s.
    'paper_short': PAPER.with_(name='paper_short', duration=60.0,
                               initial_state=ShipState(x=0.0, y=0.5, psi=1.37)),
}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != 'path':
            out[key] = _merge(out[key], value)
        elif key == 'path' and isinstance(value, dict) and isinstance(out.get(key), dict) \
                and value.get('kind', out[key]['kind']) == out[key]['kind']:
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def set_field(data: dict, dotted: str, value) -> None:
    """Set the existing field ``dotted`` of a scenario dict (e.g. 'gains.k') to value.

    Raises ConfigError, naming the key and the fields known there, when there is no such field.
    """
    if not isinstance(dotted, str):
        raise ConfigError(f'{dotted!r}: not a scenario field; name one like gains.k')
    *parents, leaf = dotted.split('.')
    d = data
    for p in parents:
        if not isinstance(d.get(p), dict):
            raise ConfigError(f'{dotted}: {p!r} is not a section of the scenario')
        d = d[p]
    if leaf not in d:
        raise ConfigError(f'{dotted}: no such scenario field (known here: '
                          f'{", ".join(sorted(d))})')
    d[leaf] = value


#: What a route's scenario gets for the keys it does not give: the reference starts in sway
#: equilibrium (the paper's u_r(0), v_r(0) belong to its sinusoid), and the robust law,
#: which holds the straight legs (the paper's law drifts off them: docs/missions.md).
ROUTE_DEFAULTS = {'reference_initial': {'equilibrium': True}, 'controller': {'law': 'robust'}}
#: The fields of a section that, when any is given, say what the user wants instead.
ROUTE_DEFAULT_FIELDS = {'reference_initial': {'equilibrium', 'u_r', 'v_r'},
                        'controller': {'law'}}


def _route_defaults(data: dict, where: str) -> dict:
    """Return data with a route's defaults for the keys it does not give (see ROUTE_DEFAULTS).

    The ship then starts on the first waypoint, heading along the first leg at the route's
    speed, unless ``initial_state`` is given.
    """
    path = data.get('path')
    if not (isinstance(path, dict) and path.get('kind') in ROUTE_KINDS):
        return data
    out = dict(data)
    for key, default in ROUTE_DEFAULTS.items():  # per field: {robust: ...} still gets the law
        given = data.get(key)
        if given is None:
            out[key] = default
        elif isinstance(given, dict) and not set(given) & ROUTE_DEFAULT_FIELDS[key]:
            out[key] = {**default, **given}
    if 'initial_state' not in data:
        route = path_from_dict(path, where + 'path').route
        (x, y), heading = route.points[0], route.leg_headings[0]
        out['initial_state'] = {'x': x, 'y': y, 'psi': heading, 'u': route.speed, 'v': 0.0,
                                'r': 0.0}
    return out


def vessel_defaults(data: dict, where: str) -> dict:
    """Return data with what its vessel gives for the keys it does not give.

    ``vessel: NAME`` (or a vessel file): the plant's hull, the nominal model of the planner and
    controller (the vessel's diagonal model at its operating point), the limits, the
    thrusters and their allocation, each unless the scenario gives its own, and the robust
    law's gains tuned for the vessel for each gain the scenario does not give. ``model: NAME``
    (or a vessel file) gives the planner and controller that vessel's nominal model instead:
    a model identified for the boat (scripts/identify_vessel.py) on the true vessel's plant.
    A scenario that gives a hull is a resolved one (e.g. a bag's): its vessel is then only
    the name of where the hull came from, and no file is read (it may be on another
    machine).
    """
    from ship_sil.vessels import load_vessel
    if isinstance(data.get('model'), str):  # a vessel whose nominal model the controller uses
        data = {**data, 'model': to_dict(load_vessel(data['model'],
                                                     f'{where}model').nominal_model())}
    name = data.get('vessel')
    if not name or data.get('hull') is not None:
        return data
    vessel = load_vessel(name, f'{where}vessel')
    out = {**data, 'vessel': vessel.name, 'hull': to_dict(vessel.hull)}
    if 'model' not in data:
        out['model'] = to_dict(vessel.nominal_model())
    for key in ('limits', 'thrusters', 'allocation'):
        if key not in data:
            out[key] = to_dict(getattr(vessel, key))
    controller = data.get('controller') or {}
    robust = controller.get('robust') or {} if isinstance(controller, dict) else None
    if vessel.robust_gains and isinstance(robust, dict):  # else the bad value is named later
        out['controller'] = {**controller, 'robust': {**dict(vessel.robust_gains), **robust}}
    return out


def scenario_from_dict(data: dict, where: str = '') -> Scenario:
    """Build a scenario from a mapping; ``base: <built-in>`` starts from that built-in."""
    if not isinstance(data, dict):
        raise ConfigError(f'{where}expected a mapping of scenario keys, got {type(data).__name__}')
    data = dict(data)
    base = data.pop('base', None)
    data = _route_defaults(data, where)
    data = vessel_defaults(data, where)
    if base is not None:
        if not isinstance(base, str) or base not in BUILTIN:
            raise ConfigError(f'{where}base: must be one of {", ".join(BUILTIN)}, got {base!r}')
        data = _merge(BUILTIN[base].to_dict(), data)
    return from_dict(Scenario, _auto_duration(data, where), where)


def _auto_duration(data: dict, where: str) -> dict:
    """Return data with ``duration: auto`` resolved on a route: until its end (Route.end).

    That is the reference's arrival at the last waypoint plus the settling margin
    (ship_planner.route.SETTLING_MARGIN), rounded down to a whole control period.
    """
    if data.get('duration') != 'auto':
        return data
    path = data.get('path')
    if not (isinstance(path, dict) and path.get('kind') in ROUTE_KINDS):
        raise ConfigError(f'{where}duration: auto needs a route (path kind waypoints or '
                          f'survey); give the duration in seconds')
    route = path_from_dict(path, where + 'path').route
    rate = data.get('control_rate', Scenario.control_rate)
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not rate > 0:
        return data  # the control rate's own check names it
    return {**data, 'duration': math.floor(route.end * rate + 1e-9) / rate}


def load_scenario(name_or_file: str) -> Scenario:
    """Return a built-in scenario by name, or load one from a YAML file.

    :raises ConfigError: naming the file and key for any bad value
    """
    if name_or_file in BUILTIN:
        return BUILTIN[name_or_file]
    path = FilePath(name_or_file)
    try:
        exists = path.exists()
    except OSError:  # e.g. a name too long to be a file
        exists = False
    if not path.suffix and not exists:
        raise ConfigError(f'scenario {name_or_file!r}: not a built-in scenario '
                          f'({", ".join(BUILTIN)}) and no such file')
    data = load_yaml_file(path, 'scenario file')
    data = {} if data is None else data
    # A vessel file named by a relative path is the scenario file's neighbour.
    for key in ('vessel', 'model'):
        vessel = data.get(key) if isinstance(data, dict) else None
        if isinstance(vessel, str) and vessel.endswith(('.yaml', '.yml')) and \
                not FilePath(vessel).is_absolute():
            data = {**data, key: str(path.parent / vessel)}
    # Named after the file before it is built, so that its checks run once.
    if isinstance(data, dict) and 'name' not in data:
        name = ''.join(c if c.isalnum() or c in '-_' else '_' for c in path.stem)
        data = {**data, 'name': name[:NAME_MAX] or 'custom'}
    try:
        return scenario_from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f'{path}: {exc}') from None


def load_yaml_file(path: FilePath, what: str):
    """Return the data of a YAML file (UTF-8, or UTF-16 with its byte order mark).

    :raises ConfigError: in one line naming the file: unreadable, not text, not valid YAML
    """
    from ship_sil import yaml_io
    import yaml
    try:
        raw = FilePath(path).read_bytes()
    except OSError as exc:
        raise ConfigError(f'{path}: cannot read the {what} ({exc.strerror})') from None
    try:
        return yaml_io.load(raw)
    except yaml.reader.ReaderError as exc:
        raise ConfigError(f'{path}: not a text file (byte {exc.position} is not UTF-8 or '
                          f'UTF-16 text); save the {what} as UTF-8 YAML') from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' at line {mark.line + 1}' if mark else ''
        problem = getattr(exc, 'problem', None)
        raise ConfigError(f'{path}: not valid YAML{at}' + (f': {problem}' if problem else '')) \
            from None
    except RecursionError:
        raise ConfigError(f'{path}: not valid YAML (nested too deeply)') from None
