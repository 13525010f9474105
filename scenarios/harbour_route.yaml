# A route from a chart: five waypoints in latitude and longitude (WGS84, decimal degrees),
# flown at 1 m/s with turns of 10 m smallest radius. The datum is the odom frame's origin and
# the vessel driver's (ship_core.geodesy.DEFAULT_DATUM, the NMEA driver's and the emulator's
# default), so the same file drives the SIL and a vessel.
#
#   python scripts/run_sil.py --scenario scenarios/harbour_route.yaml
name: harbour_route
base: paper
duration: auto             # until the ship has stopped at waypoint 5 (docs/missions.md)
path:
  kind: waypoints
  frame: geodetic
  datum_lat: 63.4380
  datum_lon: 10.3990
  points:
    - [63.43800, 10.39900]   # 1: the datum, the start
    - [63.43800, 10.40300]   # 2: 199 m east
    - [63.43950, 10.40400]   # 3
    - [63.44050, 10.40100]   # 4
    - [63.43950, 10.39850]   # 5: the end
  speed: 1.0
  turn_radius: 10.0
reference_initial:
  equilibrium: true
# The ship starts 3 m south of the first waypoint, heading east at the route's speed.
initial_state: {x: 0.0, y: -3.0, psi: 0.0, u: 1.0, v: 0.0, r: 0.0}
# Actuators of the model ship: the route's feedforward must stay inside them (it is checked
# before the run).
limits: {tau_u_max: 150.0, tau_r_max: 40.0}
controller: {law: robust}
