# The robust law on robustness_robust.yaml's runs (the same spec, seeds and draws)
# with saturating actuators: 30 N surge, 20 N m yaw.
# python scripts/campaign.py campaigns/robustness_robust_saturated.yaml --engine offline
# (scripts/robust_targets.py measures it against the robust law's targets)
name: robustness_robust_saturated
scenario:
  base: paper
  duration: 300            # the paper's path for 300 s; the verdict judges t >= 100 s
  gains: {derivative: printed}
  controller: {law: robust}
  limits: {tau_u_max: 30.0, tau_r_max: 20.0}
  disturbance:
    current: {variation: {sigma: 0.005, tau: 60.0}}
    wind: {gust: {sigma: 1.0, tau: 5.0}}
  odometry: {velocity_sigma: 0.005, yaw_rate_sigma: 0.002}
random:
  n: 100
  seed: 1
  fields:
    disturbance.current.speed: {uniform: [0.0, 0.1]}
    disturbance.current.direction: {uniform: [-3.14159, 3.14159]}
    disturbance.wind.speed: {uniform: [0.0, 10.0]}
    disturbance.wind.direction: {uniform: [-3.14159, 3.14159]}
    odometry.position_sigma: {uniform: [0.0, 0.02]}
    odometry.heading_sigma: {uniform: [0.0, 0.005]}
    mismatch.m11: {uniform: [-20, 20]}
    mismatch.m22: {uniform: [-20, 20]}
    mismatch.m33: {uniform: [-20, 20]}
    mismatch.d11: {uniform: [-20, 20]}
    mismatch.d22: {uniform: [-20, 20]}
    mismatch.d33: {uniform: [-20, 20]}
steady_after: 100
