name: two_mass_spring
description: >
  Two masses on a line: m1 driven by a known force F and joined to m2 by a linear spring k and a
  viscous damper c; m2 is held to the wall by a hardening spring with a cubic term,
  k2*x2 + kn*x2^3. Only the position of m2 is measured (one displacement sensor); x1 and both velocities
  are not.
  k, c and kn are globally identifiable.
source: >
  K. Worden, G. R. Tomlinson, Nonlinearity in Structural Dynamics: Detection, Identification and
  Modelling, IOP Publishing, 2001, Ch. 1 (multi-degree-of-freedom systems with a cubic stiffness
  element); J. P. Den Hartog, Mechanical Vibrations, 4th ed., McGraw-Hill, 1956 (two-mass
  systems). The arrangement and values are chosen.
states: [x1, v1, x2, v2]
algebraic: [Fs]
inputs: [F]
outputs: {y: x2}
constants:
  m1: 1.0      # kg
  m2: 2.0      # kg
  k2: 10.0     # N/m, wall spring, linear part
parameters:
  k: {guess: 14.0, bounds: [0, null], true: 20.0}      # N/m, linear coupling stiffness
  kn: {guess: 150.0, bounds: [0, null], true: 100.0}   # N/m^3, cubic stiffness of the wall spring
  c: {guess: 0.3, bounds: [0, null], true: 0.5}        # N*s/m, coupling damper
equations:
  e1: der(x1) = v1
  e2: m1*der(v1) = F - Fs
  e3: der(x2) = v2
  e4: m2*der(v2) = Fs - k2*x2 - kn*x2^3
  e5: Fs = k*(x1 - x2) + c*(v1 - v2)
simulation:
  # A force chirp sweeping 0.05 -> 2 Hz over 20 s, sampled at 200 Hz (4000 samples).
  solver: rk4
  dt: 5.0e-3
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, v1: 0, x2: 0, v2: 0}
  inputs:
    F: {kind: chirp, amplitude: 5.0, f0: 0.05, f1: 2.0}
