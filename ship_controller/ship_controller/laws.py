"""The tracking laws a controller can run, and the one place that builds them (no ROS).

``paper``: the paper's backstepping law (:mod:`ship_controller.backstepping`), the default.
``robust``: the same backstepping on the velocity through the water, with a current and
force estimate, a crab-angle reference and guidance (:mod:`ship_controller.robust`).
"""

from dataclasses import dataclass

from ship_controller.backstepping import BacksteppingController, Gains
from ship_controller.robust import RobustController, RobustGains
from ship_core.allocation import AllocationConfig, Allocator
from ship_core.config import param, validate
from ship_core.limits import ActuatorLimits
from ship_core.model import ShipParams
from ship_core.thrusters import Thrusters

LAWS = ('paper', 'robust')


@dataclass(frozen=True)
class LawChoice:
    """Which law the controller runs, and the gains of the robust one."""

    law: str = param('paper', 'tracking law: paper (eq. (21)-(52)) or robust (current and '
                     'force estimate, crab-angle reference)', choices=LAWS)
    robust: RobustGains = param(RobustGains(), 'gains of the robust law')

    def __post_init__(self):
        validate(self)


def make_law(choice: LawChoice, model: ShipParams, gains: Gains, limits: ActuatorLimits,
             period: float, thrusters: Thrusters = Thrusters(),
             allocation: AllocationConfig = AllocationConfig()):
    """Return the controller core of choice: its compute() and safe_compute() answer samples.

    gains are the paper law's; period [s] is the control period (the robust law's estimator
    steps with it). With fixed thrusters, the robust law's estimator and anti-windup take
    the wrench their allocation achieves (ship_core.allocation, the allocator's on the boat
    and the plant's in the SIL), not the command. With azimuths or rudders, whose wrench
    depends on their angles now and on the inflow, they take the command after the limits.
    """
    if choice.law == 'robust':
        fixed = thrusters.count and thrusters.all_fixed
        allocator = Allocator(thrusters, allocation) if fixed else None
        return RobustController(model, choice.robust, limits, dt=period, allocator=allocator)
    return BacksteppingController(model, gains, limits)
