# Seed Task 1: the 5-DOF half car with engine (AME 521 report, sections 1.3-1.5).
# `vbfmu modal experiments/halfcar_seed.yaml --out results/halfcar_seed`
name: halfcar_seed
description: >-
  Seed half car with engine: M, C, K, proportional-damping test, damped and undamped
  modes, and the frequency response to the sine road y0 sin(x / Lr) (Figures 2-3).
vehicle:
  type: halfcar_5dof
  # tire-rim assembly
  m: 75.0          # kg, each wheel
  k: 2.5e+5        # N/m, tire
  c: 1.48e+3       # N s/m, tire
  l1: 1.4          # m, rear wheel behind the body centre
  l2: 1.3          # m, front wheel ahead of the body centre
  # car body
  Mb: 1650.0       # kg
  Ib: 2330.0       # kg m^2
  k1: 2.5e+5       # N/m, suspension (each wheel)
  c1: 2.73e+3      # N s/m, suspension (each wheel)
  # engine assembly
  me: 200.0        # kg
  k2: 1.3e+5       # N/m, engine mount
  c2: 1.02e+3      # N s/m, engine mount
  d: 1.65          # m, engine mount ahead of the body centre
  speed: 20.0      # m/s, nominal; the frequency response sweeps the speed below
road:
  profile: sine    # r(x) = y0 sin(x / Lr): front y0 sin(wt), rear delayed by (l1 + l2) / v
  y0: 0.08         # m
  Lr: 10.0         # m, so omega = v / Lr
frequency_response:
  # omega = v / Lr from 0.1 to 120 rad/s. Speeds above ~70 m/s are not a real car on a
  # road: they are the seed's mapping omega = v / Lr, needed to reach the engine
  # (30 rad/s) and wheel-hop (83 rad/s) resonances on this 63 m-wavelength road.
  speed: {start: 1.0, stop: 1200.0, num: 4000, scale: log}
  axes: log
