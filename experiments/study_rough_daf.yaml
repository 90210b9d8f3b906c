# Issue 12: dynamic amplification against speed over many road-roughness realisations.
# The seed car (seed_bridge.yaml's vehicle) with gravity on, starting at rest in static
# equilibrium (no initial disturbance), crosses a clamped-clamped bridge with ISO 8608
# class B roughness on the deck: 20 speeds x 30 roughness realisations = 600 runs.
# Run: vbfmu study experiments/study_rough_daf.yaml        (LocalCluster on every core)
#
# How long: 6.4 min with 2 workers on this 2-core machine while other jobs ran (load
# average 3.5): 1.26 s per run on average, 2.1 s at 4 m/s, 0.8 s at 42 m/s (about 4 min
# on two idle cores). Interrupt it at will: the same command again resumes.
#
# Why this bridge and not the seed's: the seed bridge (400 m, f1 = 0.021 Hz) takes 60-160 s
# per rough crossing (a 400 m road excites the car's 20 Hz pitch mode all the way), so 600
# runs would take days on 2 cores. This 25 m span (f1 = 4.03 Hz, between the car's bounce,
# 3.2 Hz, and pitch, 20 Hz, modes; v_cr,1 = 2 f1 L = 201 m/s) keeps each run near 1 s.
# Static mid-span deflection under the car: P L^3 / (192 EI) = 2.0 mm.
#
# Start: at t = 0 the car is in static equilibrium on flat ground, but the rough road
# under its wheels is not flat, so it starts with a transient (pitch, damping ratio 0.45,
# gone in 0.1 s; bounce, 0.07, time constant 0.7 s). It starts 10 m before the bridge
# so that the transient has mostly decayed before the bridge at low speeds; the contact
# force, acceleration and comfort responses are over the whole run, approach included:
# acc_peak_* is the start itself (38 m/s^2 at 4 m/s), comfort leaves out the first 10 %.
#
# Roughness: wavelengths of 1 m and longer (n_max = 1 cycle/m instead of ISO's 3: the
# point-contact tires here have no footprint to filter shorter ones, and their excitation,
# up to 126 Hz at 42 m/s, would set the solver's step); the profile's period, 50 m, is
# longer than the distance driven. Four eigen modes (f4 = 36 Hz): with six, DAF_w_mid
# changes by 5e-4 (measured at 5 m/s, seed 1).
name: study_rough_daf
description: Seed car over a rough clamped-clamped bridge, DAF vs speed over 30 roughness realisations.
vehicle:
  type: rigid_2dof
  m: 2500.0      # kg
  I: 320.0       # kg m^2
  a: 4.5         # m
  k1: 5.0e+5     # N/m
  k2: 5.0e+5     # N/m
  c1: 3600.0     # N s/m
  c2: 3600.0     # N s/m
  speed: 20.0    # m/s (each run's speed comes from the study)
  x0: -10.0      # m: 10 m of rough approach before the bridge (see above)
bridge:
  L: 25.0        # m
  rho: 2000.0    # kg/m
  EI: 1.0e+9     # N m^2
  n_modes: 4
  support: clamped-clamped
  basis: eigen   # complete basis: the deflection under the wheels converges too
road:            # on the deck: adds to the deflection under each wheel
  profile: iso8608
  class: B
  seed: 1        # each run's seed comes from the study
  length: 50.0   # m, the profile's period
  n_max: 1.0     # cycles/m
options:
  convective_terms: false
  gravity: true
study:
  axes:
    vehicle.speed: {start: 4.0, stop: 42.0, num: 20}   # m/s, every 2 m/s
    road.seed: {start: 1, stop: 30, num: 30}           # 30 roughness realisations
  combine: product
  responses: [w_mid, w_contact, contact_force, acceleration, comfort]
  solver: monolithic
  window: exit          # until the rear wheel leaves the bridge
  free_vibration: 0.5   # plus half a fundamental period (0.12 s)
  points_per_period: 20
  method: LSODA
  rtol: 1.0e-6
