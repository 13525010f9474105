# A trial set for the seed paper's ship (vessels/paper.yaml: typical speed 0.3 m/s, no
# actuator limits): the manoeuvres sailed one after the other, and the safety rules that end
# the trial with zero thrust (ship_core.trials; units: N, N m, s, deg, m, m/s).
# The surge force 21 N holds 0.3 m/s (d11 = 70 kg/s); the yaw moment 10 N m holds 0.2 rad/s
# (d33 = 50 kg m^2/s).
safety:
  geofence_radius: 150.0
  speed_max: 1.2
  time_max: 900.0
  odom_timeout: 0.5
manoeuvres:
  - {kind: speed_steps, forces: [10.5, 21.0, 31.5, 10.5], hold: 20.0}
  - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 20.0, angle: 10.0, switches: 6,
     duration: 200.0}
  - {kind: zigzag, surge: 21.0, moment: -10.0, approach: 20.0, angle: 10.0, switches: 6,
     duration: 200.0}
  - {kind: zigzag, surge: 21.0, moment: 10.0, approach: 20.0, angle: 20.0, switches: 6,
     duration: 200.0}
  - {kind: zigzag, surge: 21.0, moment: -10.0, approach: 20.0, angle: 20.0, switches: 6,
     duration: 200.0}
  - {kind: turn, surge: 21.0, moment: 10.0, approach: 20.0, duration: 60.0}
  - {kind: pullout, surge: 21.0, moment: 10.0, approach: 20.0, duration: 40.0, release: 40.0}
