"""The wrench the thrusters made, from their recorded setpoints through the actuator model.

A trial bag's commands (``cmd_wrench``) are what acted only on a vessel without actuator
dynamics. With thrusters, the plant (and a boat's allocator) publishes what each thruster
was told, ``thrusters/setpoint`` (sensor_msgs/JointState, ship_plant.plant_node): the input
each propeller was asked for (``velocity``, in ``thrusters.input_unit``) and, with azimuths
or rudders, each one's allocated angle (the ``<name>/angle`` entries' ``position``).
:func:`replay` moves the vessel file's thrusters towards those setpoints period by period
with the plant's own model of them (:meth:`ship_plant.thruster_dynamics.SimulatedThrusters.
follow`: the lag, the rate limit, the thrust curve and its deadband, the angles' slew, the
rudders' forces at the inflow), from rest, and returns the wrench made over each period: on
a SIL run of the plant, the wrench that acted, to round-off.

The rudders' inflow is the ship's velocity through the water at each period's start; from a
bag it is the odometry's velocity over ground (as the allocator node takes it: no current
known). :func:`setpoint_wrench` does it for a whole trial bag (the setpoints held on its grid
by :mod:`ship_sil.analysis.trial_bags`), before the bag is split into manoeuvres, so that
the propellers' state carries over from one manoeuvre into the next as it did on the water.
"""

from dataclasses import replace

import numpy as np
from ship_core.config import ConfigError
from ship_plant.thruster_dynamics import SimulatedThrusters

#: Where ``identify_model.py --wrench`` takes the wrench from, as its summary says it.
WRENCHES = {'commands': 'the commands (cmd_wrench)',
            'setpoints': 'the thruster setpoints (thrusters/setpoint) through the actuator '
                         'model'}


def entry_names(thrusters) -> list:
    """Return the entries of a vessel's ``thrusters/setpoint``: thrusters, then the angles."""
    return thrusters.joint_names


def replay(thrusters, allocation, period: float, inputs, angles=None,
           velocities=None) -> np.ndarray:
    """Return (n, 3) surge [N], sway [N], yaw [N m] the thrusters made over each period.

    inputs: (n, m) each thruster's input setpoint held over period i (m: thrusters.count);
    angles: (n, k) the angle setpoints [rad] of the azimuths and rudders, in the order of
    ``thrusters.steered`` (needed with them); velocities: (n, 3) the ship's u, v, r through
    the water at each period's start (needed with them). The thrusters start at rest.

    :raises ConfigError: setpoints that do not fit the thrusters, or are not finite
    """
    inputs = np.asarray(inputs, dtype=float)
    steered = thrusters.steered
    if inputs.ndim != 2 or inputs.shape[1] != thrusters.count:
        raise ConfigError(f'the input setpoints have the shape {inputs.shape}; the vessel has '
                          f'{thrusters.count} thrusters ({thrusters.names or "none"})')
    n = len(inputs)
    if steered:
        if angles is None or velocities is None:
            raise ConfigError('azimuths and rudders need their angle setpoints and the '
                              "ship's velocities")
        angles = np.asarray(angles, dtype=float)
        velocities = np.asarray(velocities, dtype=float)
        if angles.shape != (n, len(steered)) or velocities.shape != (n, 3):
            raise ConfigError(f'the angle setpoints have the shape {angles.shape} and the '
                              f'velocities {velocities.shape}; expected {(n, len(steered))} '
                              f'and {(n, 3)}')
    for what, a in (('input setpoints', inputs), ('angle setpoints', angles),
                    ('velocities', velocities if steered else None)):
        if a is not None and not np.all(np.isfinite(a)):
            raise ConfigError(f'the {what} are not all finite')
    sim = SimulatedThrusters(thrusters, allocation, period)
    out = np.empty((n, 3))
    goals = list(sim.angles)  # the fixed thrusters' entries stay at rest
    for k in range(n):
        velocity = None
        if steered:
            for j, i in enumerate(steered):
                goals[i] = float(angles[k, j])
            velocity = tuple(float(x) for x in velocities[k])
        out[k] = sim.follow([float(x) for x in inputs[k]], goals, velocity)
    return out


def setpoint_wrench(tb, vessel):
    """Return the trial bag tb with its wrench (tau) made from its thruster setpoints.

    tau becomes (n, 3): tau_u, tau_r, tau_v of :func:`replay` on the bag's grid, with the
    odometry's velocities as the inflow. Before the bag's first setpoint the thrusters are
    told to stay at rest (input 0, the angles at rest).

    :raises ConfigError: a vessel without thrusters, a bag without setpoints, or setpoint
        entries that are not the vessel's thrusters (one line)
    """
    t = vessel.thrusters
    if not t.count:
        raise ConfigError(f'--wrench setpoints: the vessel {vessel.name} has no thrusters (its '
                          f'wrench acts as commanded); use --wrench commands')
    if tb.setpoints is None:
        raise ConfigError(f'--wrench setpoints: {tb.bag} has no thruster setpoints '
                          f'(thrusters/setpoint); use --wrench commands')
    want = entry_names(t)
    if list(tb.setpoint_names) != want:
        raise ConfigError(f'--wrench setpoints: {tb.bag} has the setpoints of '
                          f'{", ".join(tb.setpoint_names)}; the vessel {vessel.name} has '
                          f'{", ".join(want)} (give the vessel of the bag: --vessel)')
    values = np.array(tb.setpoints, dtype=float)
    idle = np.isnan(values).all(axis=1)
    sim = SimulatedThrusters(t, vessel.allocation, tb.period)
    values[idle] = [0.0] * t.count + [sim.angles[i] for i in t.steered]
    m = t.count
    made = replay(t, vessel.allocation, tb.period, values[:, :m], values[:, m:],
                  tb.state[:, 3:6])
    return replace(tb, tau=made[:, [0, 2, 1]])
