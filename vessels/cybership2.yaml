# CyberShip II: a 1:70 model of a supply ship (NTNU), identified in a towing tank.
name: cybership2
description: CyberShip II, 1:70 model of a supply ship, 23.8 kg, 1.255 m (NTNU)
length: 1.255
typical_speed: 0.3
hull:
  m11: 25.8
  m22: 33.8
  m33: 2.76
  m23: 1.0948
  d11: 0.72253
  d22: 0.88965
  d33: 1.9
  d23: 7.25
  d32: -0.0313
  x_uu: 1.32742
  x_uuu: 5.86643
  y_vv: 36.47287
  y_rv: 0.805
  y_vr: 0.845
  y_rr: 3.45
  n_vv: -3.95645
  n_rv: -0.13
  n_vr: -0.08
  n_rr: 0.75
nominal:
  speed: 0.3
  sway: 0.15
  yaw_rate: 0.3
robust_gains:
  current_gain: 0.1
  ki: 0.003
  integral_radius: 2.0
limits:
  tau_u_max: 2.0
  tau_r_max: 1.5
source:
  reference: >-
    R. Skjetne, O. N. Smogeli, T. I. Fossen, "A nonlinear ship manoeuvering model:
    identification and adaptive control with experiments for a model ship", Modeling,
    Identification and Control 25(1):3-27, 2004, tables 1, 2 and 4 (m = 23.8 kg,
    I_z = 1.76 kg m^2, x_g = 0.046 m; X_udot = -2.0 kg, Y_vdot = -10.0 kg, Y_rdot = N_vdot = 0,
    N_rdot = -1.0 kg m^2; X_u = -0.72253, X_|u|u = -1.32742, X_uuu = -5.86643, Y_v = -0.88965,
    Y_|v|v = -36.47287, Y_|r|v = -0.805, Y_r = -7.250, Y_|v|r = -0.845, Y_|r|r = -3.450,
    N_v = 0.03130, N_|v|v = 3.95645, N_|r|v = 0.130, N_r = -1.900, N_|v|r = 0.080,
    N_|r|r = -0.750, SI units)
  url: https://doi.org/10.4173/mic.2004.1.1
  notes: >-
    The coefficients are read from five independent codes that cite the paper and agree
    digit for digit (the original PDF was not at hand). m11 = m - X_udot = 25.8 kg,
    m22 = m - Y_vdot = 33.8 kg, m23 = m x_g - Y_rdot = 1.0948 kg m, m33 = I_z - N_rdot =
    2.76 kg m^2; each damping coefficient is minus the derivative of its name (d23 = -Y_r,
    n_vv = -N_|v|v, ...). The paper's body frame is x forward, y starboard, z down; in this
    project's x forward, y port, z up (REP-103) v, r, Y and N change sign together, which
    leaves every coefficient of the 3-DOF model as it is. The limits (2 N, 1.5 N m) are
    those of later simulation studies of this vessel (its propellers make about 4 N each
    at 2000 rpm, the fastest of the towing tests), not of the 2004 tables. typical_speed
    0.3 m/s; at 2 N the steady surge speed of the fitted curve is 0.58 m/s.
