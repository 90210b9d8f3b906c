# Seed Task 2, section 2.4: the seed case with an impulse on the front of the car.
name: seed_bridge_impulse
description: Seed case with the impulse I0 = 1.2e3 N s on the front at t_imp = (L - a)/(2 v0) (Figures 7-8).
vehicle:
  type: rigid_2dof
  m: 2500.0      # kg
  I: 320.0       # kg m^2
  a: 4.5         # m
  k1: 5.0e+5     # N/m
  k2: 5.0e+5     # N/m
  c1: 3600.0     # N s/m
  c2: 3600.0     # N s/m
  speed: 18.0    # m/s
  x0: 0.0        # m, rear contact at the left support at t = 0
  initial: {y1: 0.02, y1_dot: 0.6, y2: 0.05, y2_dot: -0.3}
bridge:
  L: 400.0       # m
  rho: 800.0     # kg/m
  EI: 7.0e+8     # N m^2
  n_modes: 3
  support: clamped-clamped
  basis: cosine
events:
  impulse:
    I0: 1200.0     # N s, on the front contact, at the default t_imp
    contact: front
options:
  convective_terms: false
  gravity: false
time:
  output_dt: 0.01
solver: cosim
master:
  algorithm: gauss-seidel
  step: 1.0e-3
  extrapolation: 2   # value, rate and second rate: w_mid error ~1e-6 of its peak (order 1: ~8e-4)
compare:
  tolerance:
    vehicle.y1: 1.0e-4
    vehicle.y2: 1.0e-4
    bridge.w_mid: 1.0e-3
