name: enzyme_mm
description: >
  An enzymatic reactor with Michaelis-Menten kinetics: substrate S fed at the rate u, converted
  to the product P at the rate Vm*S/(Km + S), the product washed out at the rate kd*P. S and P
  are measured. The rate is rational: its denominator Km + S is cleared (non-zero on the
  physical region S >= 0, Km > 0), so the model is a polynomial DAE after clearing.
source: >
  L. Michaelis, M. L. Menten, "Die Kinetik der Invertinwirkung", Biochem. Z. 49, 1913,
  pp. 333-369 (English translation: K. A. Johnson, R. S. Goody, Biochemistry 50(39), 2011,
  pp. 8264-8269); parameter values chosen.
states: [S, P]
inputs: [u]
outputs: {y1: S, y2: P}
constants: {}
parameters:
  Vm: {guess: 0.5, bounds: [0, null], true: 1.0}    # maximal rate, mM/min
  Km: {guess: 1.0, bounds: [0, null], true: 2.0}    # Michaelis constant, mM
  kd: {guess: 0.05, bounds: [0, null], true: 0.1}   # product wash-out, 1/min
equations:
  e1: der(S) = u - Vm*S/(Km + S)
  e2: der(P) = Vm*S/(Km + S) - kd*P
faults:
  f_feed: e1    # feed fault
  f_P: y2       # product sensor fault
simulation:
  solver: rk4
  dt: 0.01
  t_end: 60.0
  seed: 0
  snr_db: 50
  initial: {S: 1.0, P: 2.0}
  inputs:
    u: {kind: steps, levels: [0.2, 0.8], hold: [5, 10]}
  valid_region: ["S >= 0", "Km + S > 0"]
