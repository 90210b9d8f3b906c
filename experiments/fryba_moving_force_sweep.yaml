# The classic moving-load benchmark (Fryba, Vibration of Solids and Structures under
# Moving Loads, ch. 1): a constant force P crossing a simply supported, undamped
# Euler-Bernoulli beam at constant speed. DAF of the mid-span deflection against the
# speed parameter alpha = v / (2 f1 L); the closed-form series solution peaks near
# alpha = 0.6 with DAF ~ 1.7 while the force is on the span.
# Run: vbfmu sweep experiments/fryba_moving_force_sweep.yaml
#
# Beam: L = 20 m, rho = 1000 kg/m, EI = 1e9 N m^2: f1 = pi / (2 L^2) sqrt(EI / rho)
# = 3.927 Hz, v_cr,1 = 2 f1 L = 157.1 m/s. Static mid-span deflection P L^3 / (48 EI)
# = 16.7 mm for P = 100 kN.
name: fryba_moving_force_sweep
description: Constant moving force on a simply supported beam, DAF vs alpha (Fryba).
vehicle:
  type: moving_force
  forces: [1.0e+5]    # N, downward
  offsets: [0.0]
  speed: 50.0         # m/s (replaced by each speed of the sweep)
  x0: 0.0
bridge:
  L: 20.0
  rho: 1000.0
  EI: 1.0e+9
  n_modes: 5
  support: simply-supported
  basis: sine
options:
  gravity: false      # a moving force carries its load itself
sweep:
  # alpha = 0.05 .. 1.5 (v = 7.85 .. 235.6 m/s)
  speeds: {start: 7.853981633974483, stop: 235.61944901923448, num: 30}
  responses: [w_mid, w_contact, contact_force]
  window: on_span       # Fryba's forced phase: 0 <= t <= L / v
  rtol: 1.0e-8
