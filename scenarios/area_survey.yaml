# A lawnmower survey of a 150 m x 120 m area: lines 30 m apart along 30 deg (counter-clockwise
# from east), the first on the area's right-hand side running along that direction, flown at
# 1.0 m/s with turns of 8 m smallest radius (two 90 deg turns need 29.4 m of spacing).
#
#   python scripts/run_sil.py --scenario scenarios/area_survey.yaml
name: area_survey
base: paper
duration: auto             # until the route is done (docs/missions.md)
path:
  kind: survey
  frame: local
  area: [[0.0, 0.0], [129.9, 75.0], [69.9, 178.9], [-60.0, 103.9]]
  spacing: 30.0
  line_heading: 0.5236
  first_direction: along
  start_side: right
  speed: 1.0
  turn_radius: 8.0
reference_initial:
  equilibrium: true
# The ship starts 3 m off the first line's start (-20.2, 5.6), heading along it.
initial_state: {x: -21.7, y: 8.2, psi: 0.5236, u: 1.0, v: 0.0, r: 0.0}
limits: {tau_u_max: 200.0, tau_r_max: 60.0}
controller: {law: robust}
