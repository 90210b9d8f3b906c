# Speed study of the seed car (Task 2) over the seed bridge with gravity on: dynamic
# amplification of the mid-span deflection, of the deflection under the wheels and of the
# contact forces, and the car's peak accelerations, for speeds 5-60 m/s (replaces the
# speed sweep speed_sweep_seed.yaml: the same runs, now a one-axis study).
# Run: vbfmu study experiments/study_seed_speed.yaml        (about 15 s with 2 workers)
#
# The seed ignores gravity on purpose (NOTES.md): with its weight this 400 m bridge sags by
# about 11.7 m statically (P L^3 / (192 EI) for the car's weight at mid-span). The model
# is linear, so the DAF is still meaningful; the absolute deflections are not. The car
# starts at rest in static equilibrium (the seed's initial conditions would add a
# free vibration that has nothing to do with speed). f1 = 0.0208 Hz, so the critical speed
# v_cr,1 = 2 f1 L = 16.7 m/s lies inside the study.
name: study_seed_speed
description: Seed car on the seed bridge with gravity, DAF vs speed 5-60 m/s.
vehicle:
  type: rigid_2dof
  m: 2500.0      # kg
  I: 320.0       # kg m^2
  a: 4.5         # m
  k1: 5.0e+5     # N/m
  k2: 5.0e+5     # N/m
  c1: 3600.0     # N s/m
  c2: 3600.0     # N s/m
  speed: 18.0    # m/s (each run's speed comes from the study)
  x0: 0.0        # m, rear contact at the left support at t = 0
bridge:
  L: 400.0       # m
  rho: 800.0     # kg/m
  EI: 7.0e+8     # N m^2
  n_modes: 6
  support: clamped-clamped
  basis: eigen   # complete basis: the deflection under the wheels converges too
options:
  convective_terms: false
  gravity: true
study:
  axes:
    vehicle.speed: {start: 5.0, stop: 60.0, num: 23}   # m/s, every 2.5 m/s
  responses: [w_mid, w_contact, contact_force, acceleration, comfort]
  solver: monolithic
  window: exit          # until the rear wheel leaves the bridge
  free_vibration: 0.5   # plus half a fundamental period (24 s): the free-vibration peak
  points_per_period: 50
  method: LSODA
  rtol: 1.0e-8
