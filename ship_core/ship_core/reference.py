"""The reference sample shared by every planner and every controller."""

from typing import NamedTuple

from ship_core.limits import all_finite, MAX_EFFORT, plausible_state


class Reference(NamedTuple):
    """One reference sample: what a planner publishes (ship_interfaces/ReferenceState).

    t [s]; pose (x [m], y [m], psi [rad]) in odom; body velocities (u, v [m/s], r [rad/s]),
    their derivatives (du, dv [m/s^2], dr [rad/s^2]); feedforward tau_u [N], tau_r [N m].
    """

    t: float
    x: float
    y: float
    psi: float  # wrapped to (-pi, pi]
    u: float
    v: float
    r: float
    du: float
    dv: float
    dr: float
    tau_u: float
    tau_r: float


def plausible_reference(ref: Reference) -> bool:
    """Tell whether a reference sample is finite and physically possible."""
    return (all_finite(ref) and plausible_state(ref.x, ref.y, ref.psi, ref.u, ref.v, ref.r)
            and abs(ref.tau_u) <= MAX_EFFORT and abs(ref.tau_r) <= MAX_EFFORT)
