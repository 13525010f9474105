"""A vessel: its hull model, the diagonal model its planner and laws use, its limits, its source.

A vessel file (``vessels/<name>.yaml``, a mapping of this module's records) is data a user
copies and edits for their own boat; this module reads nothing from disk (the SIL loads the
YAML: :func:`ship_sil.vessels.load_vessel`). Every number in a vessel file carries its
source: ``source.reference`` (the publication, table and units) and ``source.notes`` (how
the file's coefficients were computed from the published ones).
"""

from dataclasses import dataclass
from typing import Tuple

from ship_core.allocation import AllocationConfig
from ship_core.config import ConfigError, param, validate
from ship_core.limits import ActuatorLimits
from ship_core.manoeuvring import ManoeuvringModel
from ship_core.model import ShipParams
from ship_core.thrusters import Thrusters


@dataclass(frozen=True)
class Source:
    """Where a vessel's numbers come from."""

    reference: str = param('', 'the publication (authors, title, year) and its table')
    url: str = param('', 'where the publication or its data can be read')
    notes: str = param('', 'how the coefficients of the file were derived from the published '
                       'ones (units, signs, formulas)')


@dataclass(frozen=True)
class OperatingPoint:
    """The motion at which the diagonal nominal model is linearised (ManoeuvringModel.nominal)."""

    speed: float = param(1.0, 'surge speed through the water', 'm/s', gt=0.0)
    sway: float = param(0.0, 'sway speed amplitude (0: the linear sway damping)', 'm/s', ge=0.0)
    yaw_rate: float = param(0.0, 'yaw rate amplitude (0: the linear yaw damping)', 'rad/s',
                            ge=0.0)


@dataclass(frozen=True)
class Vessel:
    """A vessel of the library: hull, nominal operating point, limits and provenance."""

    name: str = param('paper', 'name of the vessel (letters, digits, - and _)')
    description: str = param('', 'what the vessel is, in one line')
    length: float = param(1.0, 'length overall', 'm', gt=0.0)
    typical_speed: float = param(1.0, 'cruising speed the targets sail it at', 'm/s', gt=0.0)
    hull: ManoeuvringModel = param(ManoeuvringModel(), 'the hull model the plant integrates')
    nominal: OperatingPoint = param(OperatingPoint(), "where the planner's and the laws' "
                                    'diagonal model is linearised')
    limits: ActuatorLimits = param(ActuatorLimits(), 'the surge force and yaw moment it can '
                                   "make (the controller's and the plant's limits)")
    thrusters: Thrusters = param(Thrusters(), 'its thrusters (none: the wrench acts as '
                                 'commanded)')
    allocation: AllocationConfig = param(AllocationConfig(), 'how its wrench is shared out '
                                         'to the thrusters')
    robust_gains: Tuple[Tuple[str, object], ...] = param(
        (), "the robust law's gains tuned for this vessel: a mapping of controller.robust "
        'keys, which a scenario with this vessel takes for the keys it does not give')
    source: Source = param(Source(), 'where its numbers come from')

    @staticmethod
    def _parse_robust_gains(value, where: str) -> tuple:
        """Return a mapping of gain names to values as sorted (name, value) pairs.

        The names and values are checked against the law's gains where the vessel is loaded
        (:func:`ship_sil.vessels.load_vessel`): this foundation does not know the laws.
        """
        if value is None:
            return ()
        if not isinstance(value, dict):
            raise ConfigError(f'{where}: expected a mapping of controller.robust keys to '
                              f'values, got {value!r}')
        return tuple(sorted(value.items()))

    def __post_init__(self):
        validate(self)
        if not self.name or not all(c.isalnum() or c in '-_' for c in self.name):
            raise ConfigError(f'name: use letters, digits, "-" and "_" only, got '
                              f'{self.name!r}')

    def nominal_model(self) -> ShipParams:
        """Return the diagonal model of eq. (4) that the planner and the laws use."""
        n = self.nominal
        return self.hull.nominal(n.speed, n.sway, n.yaw_rate)
