name: friction_drive_linear
description: >
  Variant of the friction drive (friction.yaml) with a LINEAR contact law Fc = alpha*(r1*w1 - r2*w2)
  instead of the paper's squared law (31). Used to check which of the paper's printed ARRs (33), (34)
  belong to which contact law (docs/paper.md). Everything else is as in friction.yaml.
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
  e6: Fc = alpha*(r1*w1 - r2*w2)          # linear variant of (31)
faults:
  f1: e1     # electrical fault (e.g. winding)
  f2: e2     # driver-side mechanical fault
  f3: e3     # driven-side mechanical fault
  f4: y1     # current sensor fault
  f5: y2     # speed sensor fault
simulation:
  # Same protocol as friction.yaml (the R-PINN paper's, Sec. IV): RK4, h = 1e-4, 10000 samples,
  # 50 dB noise on outputs and input, a rising staircase input (kept identical to friction.yaml so
  # that the two contact laws are compared on the same kind of data; the linear law itself is
  # valid for either sign of the slip). See docs/simulation.md.
  solver: rk4
  dt: 1.0e-4
  t_end: 1.0
  seed: 0
  snr_db: 50
  initial: {i: 0, w1: 0, w2: 0}
  inputs:
    U: {kind: steps, levels: [2, 24], hold: [0.08, 0.2], order: rising}
