"""Conversion of the controller's Diagnostics to ship_interfaces/ControllerDiagnostics."""

from ship_controller.backstepping import Command
from ship_interfaces.msg import ControllerDiagnostics
from ship_plant.frames import WORLD_FRAME
from ship_plant.ros_interface import to_time


def diagnostics_msg(cmd: Command, k: int, ns: int,
                    msg: ControllerDiagnostics = None) -> ControllerDiagnostics:
    """Fill (or make) the diagnostics message of command k stamped ns nanoseconds."""
    msg = msg or ControllerDiagnostics()
    msg.status = ControllerDiagnostics.STATUS_OK
    d = cmd.diag
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    msg.step = k
    msg.x_e, msg.y_e, msg.psi_e = d.x_e, d.y_e, d.psi_e
    msg.z_u, msg.z_v, msg.z_r, msg.v4 = d.z_u, d.z_v, d.z_r, d.v4
    msg.tau_u, msg.tau_r = d.tau_u, d.tau_r
    msg.saturated = cmd.saturated
    return msg


def watchdog_msg(status: int, k: int, ns: int,
                 msg: ControllerDiagnostics = None) -> ControllerDiagnostics:
    """Fill (or make) the diagnostics of a watchdog's zero command: errors NaN, status set."""
    msg = msg or ControllerDiagnostics()
    msg.header.stamp = to_time(ns)
    msg.header.frame_id = WORLD_FRAME
    msg.step = k
    nan = float('nan')
    msg.x_e = msg.y_e = msg.psi_e = msg.z_u = msg.z_v = msg.z_r = msg.v4 = nan
    msg.tau_u = msg.tau_r = 0.0
    msg.saturated = False
    msg.status = status
    return msg
