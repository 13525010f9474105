"""Conversion of the controller's Diagnostics to ship_interfaces/ControllerDiagnostics.

As message objects (diagnostics_msg, watchdog_msg) and as serialized CDR (DiagnosticsCdr,
what the controller publishes; ship_ros_common.cdr). Both take their fields from
diagnostics_fields and zero_fields (watchdog_fields).

And of the robust law's estimator (ship_controller.robust: EstimatorState, CrabReference) to
ship_interfaces/ControllerEstimate: estimate_fields (ESTIMATE_FIELDS), estimate_msg.
"""

from typing import Optional

from ship_controller.backstepping import Command
from ship_controller.robust import CrabReference, EstimatorState
from ship_core.frames import WORLD_FRAME
from ship_interfaces.msg import ControllerDiagnostics, ControllerEstimate
from ship_ros_common import cdr
from ship_ros_common.stamps import to_time

#: ControllerDiagnostics after its header: uint64 step, 9 float64 (x_e ... tau_r), bool
#: saturated, uint8 status.
LAYOUT = cdr.StampedLayout('ControllerDiagnostics', 'Q' + 'd' * 9 + '?B')
FIELDS = ('step', 'x_e', 'y_e', 'psi_e', 'z_u', 'z_v', 'z_r', 'v4', 'tau_u', 'tau_r',
          'saturated', 'status')


def diagnostics_fields(cmd: Command, k: int,
                       status: int = ControllerDiagnostics.STATUS_OK) -> tuple:
    """Return the FIELDS of the diagnostics of command k computed by the law.

    status: STATUS_OK for the law's own command, STATUS_LAW_FAILED when cmd is the zero
    thrust that replaced an unusable one (the fields say what the law computed).
    """
    d = cmd.diag
    return (k, d.x_e, d.y_e, d.psi_e, d.z_u, d.z_v, d.z_r, d.v4, d.tau_u, d.tau_r,
            cmd.saturated, status)


def zero_fields(status: int, k: int) -> tuple:
    """Return the FIELDS of a zero command the law did not compute: errors NaN, tau zero.

    A watchdog's (STALE_*), a refused odometry sample's (REFUSED_ODOMETRY), or a law's that
    raised (LAW_FAILED).
    """
    nan = float('nan')
    return (k, nan, nan, nan, nan, nan, nan, nan, 0.0, 0.0, False, status)


#: The fields of a watchdog's zero command (zero_fields).
watchdog_fields = zero_fields


class DiagnosticsCdr:
    """ControllerDiagnostics as serialized CDR: the bytes rclpy makes of the same fields."""

    def __init__(self):
        self.encoder = LAYOUT.encoder(WORLD_FRAME)

    def encode(self, ns: int, fields: tuple) -> bytes:
        """Return the CDR of the diagnostics stamped ns with FIELDS fields."""
        return self.encoder.encode(ns, *fields)


def _filled(msg: ControllerDiagnostics, ns: int, fields: tuple) -> ControllerDiagnostics:
    msg = msg or ControllerDiagnostics()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    for name, value in zip(FIELDS, fields):
        setattr(msg, name, value)
    return msg


def diagnostics_msg(cmd: Command, k: int, ns: int,
                    msg: ControllerDiagnostics = None) -> ControllerDiagnostics:
    """Fill (or make) the diagnostics message of command k stamped ns nanoseconds."""
    return _filled(msg, ns, diagnostics_fields(cmd, k))


def watchdog_msg(status: int, k: int, ns: int,
                 msg: ControllerDiagnostics = None) -> ControllerDiagnostics:
    """Fill (or make) the diagnostics of a watchdog's zero command: errors NaN, status set."""
    return _filled(msg, ns, watchdog_fields(status, k))


#: ControllerEstimate after its header, in the order of the message.
ESTIMATE_FIELDS = ('step', 'current_x', 'current_y', 'bias_u', 'bias_v', 'bias_r',
                   'integral_x', 'integral_y', 'course_offset', 'sideslip_offset',
                   'filter_x', 'filter_y', 'filter_yaw', 'filter_u', 'filter_v', 'filter_r',
                   'crab_yaw', 'crab_u', 'crab_v', 'crab_r', 'crab_du', 'crab_dv', 'crab_r_ff',
                   'water_x', 'water_y', 'course_offset_rate', 'sideslip_offset_rate',
                   'course_pull', 'sector', 'integrating')
#: CrabReference's fields as ControllerEstimate's (every one of them).
CRAB_FIELDS = {'psi': 'crab_yaw', 'u': 'crab_u', 'v': 'crab_v', 'r': 'crab_r', 'du': 'crab_du',
               'dv': 'crab_dv', 'wx': 'water_x', 'wy': 'water_y',
               'course_offset_d': 'course_offset_rate',
               'sideslip_offset_d': 'sideslip_offset_rate', 'r_ff': 'crab_r_ff',
               'course_pull': 'course_pull', 'sector': 'sector'}
assert set(CRAB_FIELDS) == set(CrabReference._fields), CRAB_FIELDS
assert set(ESTIMATE_FIELDS) == {'step', *EstimatorState._fields, *CRAB_FIELDS.values()}


def estimate_fields(est: EstimatorState, crab: Optional[CrabReference], k: int) -> tuple:
    """Return the ESTIMATE_FIELDS of the robust law's state est with crab reference crab.

    k: the control step of the command it belongs to. crab None (no command of the law yet):
    the crab fields are NaN (sector false).
    """
    nan = float('nan')
    c = {CRAB_FIELDS[name]: float(value) for name, value in crab._asdict().items()} \
        if crab is not None else {}
    c['sector'] = bool(crab is not None and crab.sector)
    values = {'step': int(k), **{name: float(v) for name, v in est._asdict().items()},
              'integrating': bool(est.integrating), **c}
    return tuple(values.get(name, nan) for name in ESTIMATE_FIELDS)


def estimate_msg(est: EstimatorState, crab: Optional[CrabReference], k: int, ns: int,
                 msg: ControllerEstimate = None) -> ControllerEstimate:
    """Fill (or make) the estimate message of command k stamped ns nanoseconds."""
    msg = msg or ControllerEstimate()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    for name, value in zip(ESTIMATE_FIELDS, estimate_fields(est, crab, k)):
        setattr(msg, name, value)
    return msg
