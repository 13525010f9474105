"""The simulated thrusters: the allocation, then each propeller's deadband, lag and limits.

Each control period :meth:`SimulatedThrusters.step` takes the wrench that reached the
actuators, allocates it (:class:`ship_core.allocation.Allocator`, the allocation a boat's
allocator makes), turns each thrust setpoint into its input (the inverse thrust curve,
clipped to the range, zero inside the deadband), moves each propeller's input towards it
(first-order lag, exact over the period for the held setpoint, then the rate limit), and
returns the wrench the thrusters make over the period: each thrust at the period's mean
input, B f.

With azimuths or propellers with rudders (``Thrusters.kinds``) the allocation is
:class:`ship_core.allocation.SteeredAllocator`, given the ship's velocity through the water
at the period's start (the rudders' inflow), each propeller's thrust and each angle then.
Each angle then turns towards its allocated one at its slew rate (clipped to its range), and
the wrench over the period is made at the period's mean angles and inputs: an azimuth's
thrust along its direction, a rudder's force at the inflow of that velocity and its
propeller's thrust (``ship_core.rudder``).

What follows the allocation, from the input and angle setpoints on, is
:meth:`SimulatedThrusters.follow`: the one model of the thrusters, which the plant steps and
a replay of recorded setpoints (``ship_sil.analysis.actuator_wrench``) calls alone.
"""

import math

from ship_core import rudder
from ship_core.allocation import AllocationConfig, Allocator, slewed, SteeredAllocator
from ship_core.thrusters import Thrusters


class SimulatedThrusters:
    """The thrusters of a simulated vessel, stepped once per control period."""

    def __init__(self, thrusters: Thrusters, allocation: AllocationConfig, period: float):
        self.thrusters = thrusters
        self.steered = not thrusters.all_fixed  # azimuths or rudders: SteeredAllocator
        kind = SteeredAllocator if self.steered else Allocator
        self.allocator = kind(thrusters, allocation)
        self.columns = thrusters.columns()
        self.period = period
        n = thrusters.count
        self.decay = [math.exp(-period / tc) if tc > 0.0 else 0.0
                      for tc in thrusters.time_constant]
        self.inputs = [0.0] * n  # each propeller's input n at the current time
        self.setpoints = [0.0] * n  # the thrusts [N] the allocation asked for last
        self.targets = [0.0] * n  # the inputs those thrusts need (the inverse curve)
        self.thrusts = [0.0] * n  # the thrusts [N] they made over the last period
        # The angles (azimuth: direction of the thrust, rudder: rudder angle) now and asked for,
        # their mean rate over the last period, and each rudder's normal force F_N [N] then.
        self.angles = list(self.allocator.rest) if self.steered else []
        self.angle_setpoints = list(self.angles)
        self.angle_rates = [0.0] * len(self.angles)
        self.normal_forces = [0.0] * len(self.angles)

    def step(self, tau_u: float, tau_r: float, velocity=None) -> tuple:
        """Return (surge, sway, yaw, saturated): what the thrusters make over one period.

        velocity: the ship's (u, v, r) through the water at the period's start (used by
        azimuths and rudders only).
        """
        t = self.thrusters
        if self.steered:
            velocity = velocity or (0.0, 0.0, 0.0)
            allocation = self.allocator.allocate(tau_u, tau_r, velocity, self.thrusts,
                                                 self.angles)
            angles = allocation.angles
        else:
            allocation, angles = self.allocator.allocate(tau_u, tau_r), ()
        self.setpoints = list(allocation.thrusts)
        targets = [t.input_for(i, thrust) for i, thrust in enumerate(self.setpoints)]
        surge, sway, yaw = self.follow(targets, angles, velocity)
        return surge, sway, yaw, allocation.saturated

    def follow(self, targets, angles=(), velocity=None) -> tuple:
        """Return (surge, sway, yaw) the thrusters make over one period towards setpoints.

        targets: each propeller's input setpoint, held over the period (the inputs of
        ``thrusters/setpoint``); angles: with azimuths or rudders, an angle setpoint per
        thruster [rad] (as ``SteeredAllocation.angles``: only the azimuths' and the rudders'
        are used), else none; velocity: the ship's (u, v, r) through the water at the
        period's start (azimuths and rudders only).
        What :meth:`step` does after the allocation; a replay of recorded setpoints calls it
        alone (ship_sil.analysis.actuator_wrench).
        """
        self.targets = list(targets)
        self._move_propellers()
        if not self.steered:
            surge = sway = yaw = 0.0
            for (cu, cv, cr), made in zip(self.columns, self.thrusts):
                surge += cu * made
                sway += cv * made
                yaw += cr * made
            return surge, sway, yaw
        t = self.thrusters
        velocity = velocity or (0.0, 0.0, 0.0)
        self.angle_setpoints = list(angles)
        before, self.angles = self.angles, slewed(t, self.angles, self.angle_setpoints,
                                                  self.period)
        self.angle_rates = [(a1 - a0) / self.period for a0, a1 in zip(before, self.angles)]
        mean = [0.5 * (a0 + a1) for a0, a1 in zip(before, self.angles)]
        flows = {i: rudder.inflow(t, i, *velocity, self.thrusts[i]) for i in t.rudders}
        for i, flow in flows.items():
            self.normal_forces[i] = rudder.normal_force(t, i, flow, mean[i])
        return self.allocator.wrench(self.thrusts, mean, velocity, flows)

    def _move_propellers(self) -> None:
        """Move each propeller towards its target input; set the thrusts made over the period."""
        t = self.thrusters
        for i, target in enumerate(self.targets):
            n0 = self.inputs[i]
            n1 = target + (n0 - target) * self.decay[i]
            if t.rate_max[i] > 0.0:
                step = t.rate_max[i] * self.period
                n1 = min(max(n1, n0 - step), n0 + step)
            self.inputs[i] = n1
            self.thrusts[i] = t.thrust(i, 0.5 * (n0 + n1))
