"""A library vessel's standard trial set, sailed open loop through the plant core.

Each manoeuvre is one :class:`ship_core.trials.Trial` of its own, from rest at the origin,
fed with the plant's state as odometry (optionally with Gaussian noise on the pose and the
velocities, and under a constant current), answering the wrench the plant is stepped with,
as the boat-side trial machine would on a vessel. What is kept per manoeuvre is a
:class:`ship_sil.analysis.identify.Recording` of the odometry and the wrench the actuators
made, and the trial's phase record.

The amplitudes come from the vessel file, as a skipper would choose them from the boat's
data: the approach force holds the typical speed U (:func:`vessel_responses.surge_force`),
the yaw moment is the whole yaw-moment limit (:func:`vessel_responses.turn_moments`), the
speed steps hold 0.5 U, U, 1.5 U and 0.5 U again for ``STEP_HOLD`` surge time constants.
"""

from dataclasses import dataclass

import numpy as np
from ship_core.trials import Manoeuvre, Odometry, Safety, Trial
from ship_plant.plant import Current, Disturbance, Plant, ShipState
from ship_sil.analysis import vessel_responses as vr
from ship_sil.analysis.identify import Recording

PERIOD = vr.PERIOD
STEP_FACTORS = (0.5, 1.0, 1.5, 0.5)
TURN_DURATION = 180.0  # [s]
ZIGZAG_DURATION = 400.0  # [s] at most
PULLOUT_TURN, PULLOUT_RELEASE = 60.0, 90.0  # [s]

#: The names of the standard set, in the order they are sailed.
STANDARD = ('speed steps', 'zigzag 10/10 port first', 'zigzag 10/10 starboard first',
            'zigzag 20/20 port first', 'zigzag 20/20 starboard first', 'turn port',
            'turn starboard', 'pullout port')
#: Fitted on by default; the rest (the 20/20 zig-zag to starboard and both turning circles)
#: are held out for the validation. The pull-out is fitted on: its turn and release pass
#: through every yaw rate from the steady turn's to none, which the zig-zags at one speed do
#: not, and which separates the linear yaw damping from the quadratic and cross-flow terms.
FIT_SET = ('speed steps', 'zigzag 10/10 port first', 'zigzag 10/10 starboard first',
           'zigzag 20/20 port first', 'pullout port')


@dataclass(frozen=True)
class Noise:
    """Gaussian noise of the odometry (0: off)."""

    position: float = 0.0  # [m] on x and y
    heading: float = 0.0  # [rad]
    speed: float = 0.0  # [m/s] on u and v
    yaw_rate: float = 0.0  # [rad/s]


def standard_set(vessel) -> list:
    """Return the standard manoeuvres of a vessel, named as in :data:`STANDARD`."""
    u = vessel.typical_speed
    force = vr.surge_force(vessel, u)
    moment = vr.turn_moments(vessel)[-1]
    lag = vr.surge_time_constant(vessel, u)
    approach = 8.0 * lag
    hold = vr.STEP_HOLD * max(vr.surge_time_constant(vessel, f * u) for f in STEP_FACTORS)
    out = [Manoeuvre(kind='speed_steps', forces=tuple(vr.surge_force(vessel, f * u)
                                                      for f in STEP_FACTORS), hold=hold)]
    for angle in (10.0, 20.0):
        for sign in (1.0, -1.0):
            out.append(Manoeuvre(kind='zigzag', surge=force, moment=sign * moment,
                                 approach=approach, angle=angle, switches=6,
                                 duration=ZIGZAG_DURATION))
    for sign in (1.0, -1.0):
        out.append(Manoeuvre(kind='turn', surge=force, moment=sign * moment,
                             approach=approach, duration=TURN_DURATION))
    out.append(Manoeuvre(kind='pullout', surge=force, moment=moment, approach=approach,
                         duration=PULLOUT_TURN, release=PULLOUT_RELEASE))
    return out


def safety_for(vessel, manoeuvre: Manoeuvre) -> Safety:
    """Return generous safety rules for a manoeuvre of a vessel in the SIL."""
    span = manoeuvre.approach + manoeuvre.duration + manoeuvre.release + \
        manoeuvre.hold * len(manoeuvre.forces)
    speed = 2.0 * max(vessel.typical_speed, 0.1)
    return Safety(geofence_radius=speed * span + 20.0 * vessel.length,
                  speed_max=2.0 * speed, time_max=1.5 * span + 10.0,
                  odom_timeout=5.0 * PERIOD)


def sail(vessel, manoeuvre: Manoeuvre, noise: Noise = Noise(), current=(0.0, 0.0),
         seed: int = 0, safety: Safety = None, hull=None, commanded: bool = False) -> tuple:
    """Sail one manoeuvre; return (Recording, Trial) (the trial holds the phase record).

    current: (speed [m/s], direction [rad]) of a constant current. hull: sail this hull
    instead of the vessel's own (with the vessel's limits and thrusters). commanded: record
    the wrench commanded (what a bag of a boat without thrust feedback holds) instead of the
    one the actuators made.
    """
    speed, direction = current
    dist = Disturbance(current=Current(speed=speed, direction=direction)) if speed > 0 \
        else Disturbance()
    plant = Plant(hull if hull is not None else vessel.hull, ShipState(), PERIOD,
                  disturbance=dist, limits=vessel.limits, thrusters=vessel.thrusters,
                  allocation=vessel.allocation)
    trial = Trial([manoeuvre], safety if safety is not None else safety_for(vessel, manoeuvre))
    rng = np.random.default_rng(seed)
    sd = np.array([noise.position, noise.position, noise.heading, noise.speed, noise.speed,
                   noise.yaw_rate])
    rows, made = [], []
    while True:
        t = plant.t
        meas = np.array(plant.state) + sd * rng.standard_normal(6)
        cmd = trial.step(t, Odometry(t, *meas))
        if cmd.finished:
            break
        tau_u, tau_r, _ = plant.step(cmd.tau_u, cmd.tau_r)
        rows.append((t, *meas))
        made.append((cmd.tau_u, cmd.tau_r, 0.0) if commanded else
                    (tau_u, tau_r, plant.sway_force))
    a, w = np.array(rows), np.array(made)
    rec = Recording(manoeuvre.name, a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5],
                    a[:, 6], w[:, 0], w[:, 1], w[:, 2])
    return rec, trial


def sail_set(vessel, noise: Noise = Noise(), current=(0.0, 0.0), seed: int = 0,
             names=STANDARD, commanded: bool = False) -> dict:
    """Sail the named manoeuvres of the standard set; return {name: (Recording, Trial)}."""
    out = {}
    for i, m in enumerate(standard_set(vessel)):
        if m.name in names:
            out[m.name] = sail(vessel, m, noise, current, seed + 1000 * i,
                               commanded=commanded)
    return out


def set_safety(vessel, manoeuvres) -> Safety:
    """Return generous safety rules for manoeuvres sailed one after the other in the SIL.

    Those of :func:`safety_for` each manoeuvre, with the geofence and the time limit of
    the whole set (their sums) and the same speed limit and odometry timeout.
    """
    each = [safety_for(vessel, m) for m in manoeuvres]
    return Safety(geofence_radius=sum(s.geofence_radius for s in each),
                  speed_max=each[0].speed_max, time_max=sum(s.time_max for s in each),
                  odom_timeout=each[0].odom_timeout)
