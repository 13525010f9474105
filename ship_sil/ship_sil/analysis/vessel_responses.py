"""Open-loop responses of a library vessel: speed steps and turning circles, through the plant.

Each vessel is sailed by the plant core (:class:`ship_plant.plant.Plant`: its hull, limits
and thrusters, as in a SIL run) with open-loop commands, no controller, in calm water:

* **speed steps**: from rest, the surge force that holds 0.5 U, then U, then 1.5 U in steady
  motion (U the vessel's ``typical_speed``; the force D_u(u) of the hull's surge damping,
  clipped to the surge limit), each held for ``STEP_HOLD`` surge time constants (the
  longest of the three speeds');
* **turning circles**: from straight motion at U under the force that holds it, a yaw
  moment step at ``TURN_START`` s of half and of the whole yaw-moment limit (a vessel
  without one: the moment that holds ``TURN_RATE_NO_LIMIT`` in a pure yaw of its linear
  damping, d33 r), the surge force held, for ``TURN_DURATION`` s.

What each returns is the sampled trajectory; :func:`figure` draws both in one PNG.
"""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from ship_plant.plant import Plant, ShipState  # noqa: E402

PERIOD = 0.02  # [s], the scenarios' 50 Hz
STEP_FACTORS = (0.5, 1.0, 1.5)  # of the typical speed
STEP_HOLD = 8.0  # surge time constants per step
TURN_START = 10.0  # [s]
TURN_DURATION = 240.0  # [s]
TURN_FRACTIONS = (0.5, 1.0)  # of the yaw-moment limit
TURN_RATE_NO_LIMIT = 0.2  # [rad/s]
SIZE, DPI = (12.0, 7.0), 100


def surge_force(vessel, speed: float) -> float:
    """Return the surge force [N] that holds a speed [m/s] straight ahead, within the limit."""
    force = float(vessel.hull.damping(speed, 0.0, 0.0)[0])
    return min(force, vessel.limits.tau_u_max)


def surge_time_constant(vessel, speed: float) -> float:
    """Return m11 over the surge damping's slope at a speed [s] (the linearised lag)."""
    h = 1e-4 * max(speed, 1e-3)
    slope = (vessel.hull.damping(speed + h, 0.0, 0.0)[0]
             - vessel.hull.damping(speed - h, 0.0, 0.0)[0]) / (2 * h)
    return vessel.hull.m11 / slope


def _plant(vessel, u0: float) -> Plant:
    return Plant(vessel.hull, ShipState(u=u0), PERIOD, limits=vessel.limits,
                 thrusters=vessel.thrusters, allocation=vessel.allocation)


def _sail(plant: Plant, commands) -> dict:
    """Step the plant through [(tau_u, tau_r)]; return t, state and applied wrench arrays.

    applied: (surge force, yaw moment, sway force) the actuators made over each period.
    """
    t, state, applied = [plant.t], [plant.state], [(0.0, 0.0, 0.0)]
    for tau_u, tau_r in commands:
        made = plant.step(tau_u, tau_r)
        t.append(plant.t)
        state.append(plant.state)
        applied.append((made[0], made[1], plant.sway_force))
    return {'t': np.array(t), 'state': np.array(state), 'applied': np.array(applied)}


def speed_steps(vessel) -> dict:
    """Return the speed-step response: t, state, applied wrench, and the steps' forces."""
    u = vessel.typical_speed
    hold = STEP_HOLD * max(surge_time_constant(vessel, f * u) for f in STEP_FACTORS)
    n = int(round(hold / PERIOD))
    forces = [surge_force(vessel, f * u) for f in STEP_FACTORS]
    out = _sail(_plant(vessel, 0.0), [(f, 0.0) for f in forces for _ in range(n)])
    out.update(forces=forces, hold=hold)
    return out


def turn_moments(vessel) -> list:
    """Return the yaw moments [N m] of the turning circles."""
    limit = vessel.limits.tau_r_max
    whole = limit if np.isfinite(limit) else vessel.hull.d33 * TURN_RATE_NO_LIMIT
    return [f * whole for f in TURN_FRACTIONS]


def turning(vessel, moment: float) -> dict:
    """Return a turning circle's response under a yaw moment step [N m]."""
    force = surge_force(vessel, vessel.typical_speed)
    before = int(round(TURN_START / PERIOD))
    after = int(round(TURN_DURATION / PERIOD)) - before
    out = _sail(_plant(vessel, vessel.typical_speed),
                [(force, 0.0)] * before + [(force, moment)] * after)
    out.update(moment=moment, force=force)
    return out


def steady_turn(run: dict) -> dict:
    """Return the last 30 s's mean yaw rate [rad/s], speed [m/s] and turning radius [m]."""
    last = run['t'] >= run['t'][-1] - 30.0
    s = run['state'][last]
    r = float(np.mean(s[:, 5]))
    speed = float(np.mean(np.hypot(s[:, 3], s[:, 4])))
    return {'yaw_rate': r, 'speed': speed, 'radius': speed / abs(r) if r else np.inf}


def figure(vessel, path: Path) -> Path:
    """Draw the speed steps and the turning circles of a vessel into one PNG."""
    steps = speed_steps(vessel)
    turns = [turning(vessel, m) for m in turn_moments(vessel)]
    fig, axes = plt.subplots(2, 2, figsize=SIZE, dpi=DPI)
    ax = axes[0][0]
    ax.plot(steps['t'], steps['state'][:, 3], 'k')
    for f in STEP_FACTORS:
        ax.axhline(f * vessel.typical_speed, color='0.7', lw=0.8, ls='--')
    ax.set(xlabel='t [s]', ylabel='surge u [m/s]',
           title=f'speed steps: {", ".join(f"{f:.3g}" for f in steps["forces"])} N')
    ax = axes[1][0]
    ax.plot(steps['t'], steps['applied'][:, 0], 'C0')
    ax.set(xlabel='t [s]', ylabel='surge force made [N]')
    ax = axes[0][1]
    for i, run in enumerate(turns):
        st = steady_turn(run)
        ax.plot(run['state'][:, 0], run['state'][:, 1], f'C{i}',
                label=f'{run["moment"]:.3g} N m: r = {st["yaw_rate"]:.3g} rad/s, '
                      f'radius {st["radius"]:.3g} m')
    ax.set(xlabel='x [m] (east)', ylabel='y [m] (north)', title='turning circles', aspect='equal')
    ax.legend(fontsize=8, loc='best')
    ax = axes[1][1]
    for i, run in enumerate(turns):
        ax.plot(run['t'], run['state'][:, 5], f'C{i}', label=f'{run["moment"]:.3g} N m')
    ax.set(xlabel='t [s]', ylabel='yaw rate r [rad/s]')
    ax.legend(fontsize=8)
    fig.suptitle(f'{vessel.name}: {vessel.description} (open loop, at U = '
                 f'{vessel.typical_speed:g} m/s, through its limits and thrusters)', fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
