# Classic moving-load benchmark (Fryba, "Vibration of solids and structures under moving
# loads", ch. 1): a constant force crossing a simply supported beam at rest, no damping.
# Speed parameter alpha = pi v / (L omega_1) = 0.32 (omega_1 = 15.79 rad/s); the static
# mid-span deflection is P L^3 / (48 EI) = 6.51 mm. The summary reports the DAF.
name: fryba_moving_force
description: Constant moving force on a simply supported beam (Fryba's closed-form case).
vehicle:
  type: moving_force
  forces: [1.0e+5]   # N, downward
  offsets: [0.0]     # m
  speed: 40.0        # m/s
  x0: 0.0            # m, the force enters at the left support at t = 0
bridge:
  L: 25.0            # m
  rho: 5000.0        # kg/m
  EI: 5.0e+9         # N m^2
  n_modes: 20
  support: simply-supported
  basis: sine
time:
  t_end: 1.25        # s: 0.625 s on the span, then free vibration of the bridge
  output_dt: 0.001
solver: monolithic
monolithic:
  method: DOP853
  rtol: 1.0e-9
  atol: 1.0e-12
