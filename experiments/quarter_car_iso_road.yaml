# Issue 6: a quarter car on a random ISO 8608 class-C road (no bridge): body acceleration,
# its PSD and the ISO 2631-1 frequency-weighted RMS go into the run summary.
name: quarter_car_iso_road
description: Quarter car at 20 m/s on an ISO 8608 class C road (seed 1), 20 s.
vehicle:
  type: quarter_car
  ms: 250.0        # kg, body (sprung) mass per wheel
  mu: 35.0         # kg, wheel (unsprung) mass
  ks: 16000.0      # N/m, suspension spring   (body mode ~1.2 Hz)
  cs: 1000.0       # N s/m, suspension damper
  kt: 160000.0     # N/m, tire                (wheel hop ~11 Hz)
  ct: 0.0          # N s/m, tire damping
  speed: 20.0      # m/s
  x0: 0.0          # m, wheel position at t = 0
road:
  profile: iso8608
  class: C         # G_d(0.1 cycles/m) = 256e-6 m^3
  seed: 1
  length: 500.0    # m, longer than the 400 m driven, so the profile does not repeat
  n_min: 0.01      # cycles/m (100 m wavelength)
  n_max: 3.0       # cycles/m (0.33 m wavelength; 60 Hz at 20 m/s)
options:
  gravity: false
time:
  t_end: 20.0      # s
  output_dt: 0.002 # s, 250 Hz Nyquist: covers the ISO 2631-1 band up to 80 Hz
solver: monolithic
monolithic:
  method: DOP853
  rtol: 1.0e-7     # ample for comfort figures; 102k f-evals vs 156k at 1e-8
  atol: 1.0e-10
master:
  algorithm: gauss-seidel
  step: 1.0e-3
  extrapolation: 1
