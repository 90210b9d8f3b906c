# The seed car on the seed bridge with the complete clamped-clamped basis (exact beam
# eigenfunctions, symmetric and antisymmetric), 30 modes. Mode 18 of this 400 m bridge
# (19.7 rad/s) sits at the car's heave frequency (20 rad/s): the cosine basis with 3 terms
# (up to 1.8 rad/s) cannot show that response. Compare with experiments/seed_bridge.yaml.
name: seed_bridge_eigen
description: Seed case with the complete clamped-clamped eigenfunction basis, 30 modes.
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
  x0: 0.0        # m
  initial: {y1: 0.02, y1_dot: 0.6, y2: 0.05, y2_dot: -0.3}
bridge:
  L: 400.0       # m
  rho: 800.0     # kg/m
  EI: 7.0e+8     # N m^2
  n_modes: 30
  support: clamped-clamped
  basis: eigen
time:
  output_dt: 0.01
solver: monolithic
