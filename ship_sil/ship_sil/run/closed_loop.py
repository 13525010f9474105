"""Offline closed loop: plant, planner and controller of a scenario without ROS.

Runs exactly what the SIL nodes do, in one process: at control step k (t_k = k / rate) the
planner gives reference k, the controller computes command k from the plant's state k as
odometry carries it (through the odometry sensor's noise, and yaw through a quaternion,
:func:`ship_core.frames.measured_yaw`), and the plant integrates one period with that
command held (zero-order hold). A dropped odometry sample gets no command: the actuators
hold the previous one. The SIL must reproduce these numbers; test/test_sil.py compares them.

The SIL's rules for what cannot be controlled hold here too: an odometry sample that is not
plausible (:func:`ship_core.limits.plausible_state`, e.g. a NaN heading) is answered with zero
thrust (the controller's REFUSED_ODOMETRY), a law that raises or gives an unusable command is
replaced by zero thrust (``safe_compute``, LAW_FAILED), and a simulated ship whose state
leaves the plausibility bounds ends the run (:class:`ship_plant.plant.Diverged`, raised with
the plant node's line; a reference that cannot go on raises
:class:`ship_planner.planner.PlannerError`, as the planner node ends the run).
"""

from dataclasses import dataclass

import numpy as np
from ship_controller.laws import make_law
from ship_core.frames import measured_yaw
from ship_core.limits import plausible_state
from ship_planner.planner import Planner
from ship_plant.environment import OdometrySensor
from ship_plant.plant import Diverged, Plant

from ship_sil.analysis.tracking import heading_errors
from ship_sil.scenario import Scenario


@dataclass
class Trajectory:
    """Arrays of one run, one row per control step k = 0 .. steps - 1 (t = k / rate).

    state: (x, y, psi, u, v, r) of the plant at t_k (the truth); ref: the planner's Reference
    fields; cmd: (tau_u, tau_r) applied during [t_k, t_k+1); diag: the controller's
    Diagnostics (NaN where the odometry sample was dropped or refused); measured: the odometry
    (NaN where dropped). commanded: the command the controller sent for sample k (what
    cmd_wrench carries; before the actuators' delay and rate limits; NaN where dropped);
    answered: the sample reached the controller and was answered; refused: it was not
    plausible and was answered with zero thrust (REFUSED_ODOMETRY). heading_reference: the
    heading [rad] the law tracked at sample k, for a law that keeps one of its own (the robust
    law's crab heading, ``controller.crab.psi``, what its node publishes as
    ControllerEstimate.crab_yaw): its value after the sample was answered, so held from the
    law's last command where the law did not make this one (refused, LAW_FAILED), NaN before
    the law's first command and where the sample was dropped; None for a law that tracks the
    planner's heading (the paper's).
    """

    t: np.ndarray
    state: np.ndarray
    ref: np.ndarray
    cmd: np.ndarray
    saturated: np.ndarray
    diag: np.ndarray
    measured: np.ndarray
    commanded: np.ndarray = None
    answered: np.ndarray = None
    refused: np.ndarray = None
    heading_reference: np.ndarray = None

    @property
    def position_error(self) -> np.ndarray:
        """Return the true |(x - x_r, y - y_r)| [m] at every step."""
        return np.hypot(self.state[:, 0] - self.ref[:, 1], self.state[:, 1] - self.ref[:, 2])

    @property
    def heading_error(self) -> np.ndarray:
        """Return the true |wrap(psi - psi_r)| [rad] at every step (the planner's psi_r).

        (The analysis judges a crabbing law against its own heading_reference:
        :attr:`ship_sil.analysis.metrics.Run.heading_error`.)
        """
        return heading_errors(self.state[:, 2], self.ref[:, 3])


def build(scenario: Scenario):
    """Return the (plant, planner, controller) cores of a scenario."""
    s = scenario
    plant = Plant(s.plant_hull, s.initial_state, s.period, s.plant_substeps, s.disturbance,
                  s.limits, seed=s.seed, thrusters=s.thrusters, allocation=s.allocation)
    planner = Planner(s.model, s.path, s.period, s.planner_substeps, init=s.reference_initial)
    controller = make_law(s.controller, s.model, s.gains, s.limits, s.period, s.thrusters,
                          s.allocation)
    return plant, planner, controller


def simulate(scenario: Scenario, steps: int = None) -> Trajectory:
    """Run the closed loop for steps control steps (default: the scenario's duration).

    :raises Diverged: when the simulated ship's state is or becomes implausible (the SIL's
        plant ends the run there, exit 1), with the plant node's line
    :raises PlannerError: when the reference cannot go on (the SIL's planner ends the run)
    """
    plant, planner, controller = build(scenario)
    why = plant.divergence()
    if why is not None:
        raise Diverged(why)
    sensor = OdometrySensor(scenario.odometry, scenario.seed)
    n = scenario.steps if steps is None else steps
    state = np.empty((n, 6))
    measured = np.full((n, 6), np.nan)
    ref = np.empty((n, 12))
    cmd = np.empty((n, 2))
    sat = np.zeros(n, dtype=bool)
    diag = np.full((n, 15), np.nan)
    commanded = np.full((n, 2), np.nan)
    answered = np.zeros(n, dtype=bool)
    refused = np.zeros(n, dtype=bool)
    # A law with a heading reference of its own (the robust law's crab): what it tracked.
    heading_ref = np.full(n, np.nan) if hasattr(controller, 'crab') else None
    held = (0.0, 0.0)  # what the actuators keep when an odometry sample is lost
    for k in range(n):
        state[k] = plant.state
        rk = planner.reference()
        ref[k] = rk
        odom = sensor.measure(plant.state)
        if odom is not None:
            x, y, psi, u, v, r = odom
            measured[k] = odom
            answered[k] = True
            yaw = measured_yaw(psi)
            if plausible_state(x, y, yaw, u, v, r):
                c = controller.safe_compute(x, y, yaw, u, v, r, rk).command
                held = (c.tau_u, c.tau_r)
                sat[k] = c.saturated
                diag[k] = c.diag
            else:  # the controller node's rule: zero thrust at once (REFUSED_ODOMETRY)
                held = (0.0, 0.0)
                refused[k] = True
            commanded[k] = held
            crab = getattr(controller, 'crab', None)  # as the node publishes it: after the
            if crab is not None:  # command, held from the last one the law made
                heading_ref[k] = crab.psi
        cmd[k] = plant.step(*held)[:2]
        why = plant.divergence()
        if why is not None:  # the plant node ends the run here
            raise Diverged(why)
        planner.advance()
    t = np.arange(n) * scenario.period
    return Trajectory(t, state, ref, cmd, sat, diag, measured, commanded, answered, refused,
                      heading_ref)
