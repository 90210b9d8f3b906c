# Issue 6: roughness on the bridge deck. As halfcar_on_bridge.yaml, with a class B road
# profile on the deck: the ground under each tire is the deflection plus r(x).
name: halfcar_rough_bridge
description: Seed half car crossing the seed bridge with ISO 8608 class B roughness on the deck.
vehicle:
  type: halfcar_5dof
  m: 75.0          # kg, each wheel (tire-rim assembly)
  k: 2.5e+5        # N/m, tire
  c: 1.48e+3       # N s/m, tire
  l1: 1.4          # m, rear wheel behind the body centre
  l2: 1.3          # m, front wheel ahead of the body centre
  Mb: 1650.0       # kg, body
  Ib: 2330.0       # kg m^2, body pitch inertia
  k1: 2.5e+5       # N/m, suspension (each wheel)
  c1: 2.73e+3      # N s/m, suspension (each wheel)
  me: 200.0        # kg, engine
  k2: 1.3e+5       # N/m, engine mount
  c2: 1.02e+3      # N s/m, engine mount
  d: 1.65          # m, engine mount ahead of the body centre
  speed: 18.0      # m/s, the seed bridge crossing speed
  x0: 0.0          # m, rear wheel at the left support at t = 0
  # a disturbed start, as in the seed bridge case, so the car's own modes show
  initial: {xb: 0.02, theta_b: 0.01, xb_dot: 0.3}
bridge:
  L: 400.0         # m
  rho: 800.0       # kg/m
  EI: 7.0e+8       # N m^2
  n_modes: 3
  support: clamped-clamped
  basis: cosine
road:              # ISO 8608 class B roughness lying on the deck (adds to the deflection)
  profile: iso8608
  class: B
  seed: 2
  length: 500.0
options:
  convective_terms: false
  gravity: false
time:
  output_dt: 0.01  # s; t_end: the front wheel reaches x = L
solver: cosim
master:
  algorithm: gauss-seidel
  step: 1.0e-3
  extrapolation: 1
compare:
  tolerance:
    vehicle.xb: 1.0e-4
    vehicle.theta_b: 1.0e-4
    vehicle.xe: 1.0e-4
    bridge.w_mid: 1.0e-3
