name: friction_drive
description: >
  DC motor (driver) turning a wheel (driven device) through a friction contact; the R-PINN paper's
  worked example, equations (27)-(32), with the squared contact law (31) as printed.
  The squared law Fc = alpha*(r1*w1 - r2*w2)^2 is physical only while the slip r1*w1 - r2*w2 is
  non-negative: when the voltage falls, the heavier driven wheel overruns the driver, the slip turns
  negative, and the squared law then accelerates it further, a finite-time blow-up in simulation.
  The default simulation input is therefore a rising staircase, never a falling one.
source: >
  Redundancy-Aware Physics Informed Neural Networks (R-PINNs), Section IV, eqs. (27)-(32).
  R, Ke, L are the paper's values. The paper's reference [13] (rig details) is not available, so
  J1, J2, r1, r2, b2 and the true alpha, b1 are values chosen for a plausible rig.
states: [i, w1, w2]
algebraic: [TL, Ts, Fc]
inputs: [U]
outputs: {y1: i, y2: w2}
constants:
  R: 0.08      # Ohm, rotor resistance (paper)
  Ke: 0.1      # V*s/rad, electromotive force constant (paper)
  L: 0.005     # H, inductance (paper)
  J1: 0.005    # kg*m^2, driver inertia (chosen)
  J2: 0.04     # kg*m^2, driven wheel inertia (chosen)
  b2: 0.05     # N*m*s, driven-side viscous friction (chosen)
  r1: 0.05     # m, driver radius (chosen)
  r2: 0.10     # m, driven radius (chosen)
parameters:
  alpha: {guess: 100.0, bounds: [0, null], true: 200.0}   # N*s^2/m^2, contact quality coefficient
  b1: {guess: 0.005, bounds: [0, null], true: 0.01}      # N*m*s, driver viscous friction
equations:
  e1: L*der(i) = U - R*i - Ke*w1          # (27)
  e2: J1*der(w1) = Ke*i - b1*w1 + TL      # (28)
  e3: J2*der(w2) = Ts - b2*w2             # (29)
  e4: TL = -Fc*r1                         # (30)
  e5: Ts = Fc*r2                          # (30)
  e6: Fc = alpha*(r1*w1 - r2*w2)^2        # (31)
faults:
  f1: e1     # electrical fault (e.g. winding)
  f2: e2     # driver-side mechanical fault
  f3: e3     # driven-side mechanical fault
  f4: y1     # current sensor fault
  f5: y2     # speed sensor fault
simulation:
  # The R-PINN paper's protocol (Sec. IV): fixed-step RK4 with h = 1e-4, N_d = 10000 samples
  # (t = 0 ... 0.9999 s), a step input of variable amplitude and period, 50 dB white Gaussian
  # noise on the measured outputs and on the input. See docs/simulation.md.
  solver: rk4
  dt: 1.0e-4
  t_end: 1.0
  seed: 0
  snr_db: 50
  initial: {i: 0, w1: 0, w2: 0}
  inputs:
    # A RISING staircase: the squared contact law (31) holds only for non-negative slip
    # r1*w1 - r2*w2. A falling voltage lets the heavier driven wheel overrun the driver, the slip
    # turns negative and the squared law then accelerates it further (finite-time blow-up), so
    # the levels (random in [2, 24] V) are sorted to rise, each held a random 0.08-0.2 s.
    U: {kind: steps, levels: [2, 24], hold: [0.08, 0.2], order: rising}
  valid_region: ["r1*w1 - r2*w2 >= 0"]   # slip >= 0: where the squared law (31) is physical
