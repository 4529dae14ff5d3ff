name: pk_two_step
description: >
  Linear two-compartment pharmacokinetic model with an infusion of known rate u into the central
  compartment (gain b = 1/V), elimination k01 from the central compartment and exchange rates
  k21 (1 -> 2), k12 (2 -> 1); only the central compartment is measured (y = x1). Step (on/off)
  infusions. The input-output equation y'' + (k01 + k12 + k21) y' + k01 k12 y = b u' + b k12 u has
  four coefficients that give back all four parameters (globally identifiable). The jumps of u
  are where b shows in the u' term.
source: >
  R. Bellman, K. J. Astrom, "On structural identifiability", Mathematical Biosciences 7(3-4), 1970,
  pp. 329-339 (two-compartment example); K. Godfrey, Compartmental Models and Their Application,
  Academic Press, 1983, Ch. 1 and Ch. 6 (identifiability of the two-compartment model with input
  and output in compartment 1). Rate values are chosen (time in hours).
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters:
  k01: {guess: 0.12, bounds: [0, null], true: 0.2}   # 1/h, elimination from compartment 1
  k12: {guess: 0.45, bounds: [0, null], true: 0.3}   # 1/h, transfer 2 -> 1
  k21: {guess: 0.3, bounds: [0, null], true: 0.5}    # 1/h, transfer 1 -> 2
  b: {guess: 0.7, bounds: [0, null], true: 0.5}      # 1/L, input gain 1/V
equations:
  e1: der(x1) = -(k01 + k21)*x1 + k12*x2 + b*u
  e2: der(x2) = k21*x1 - k12*x2
simulation:
  # Four days of infusions at random rates (each held 1-3 h), sampled every 2.4 min. (Two days
  # with 2-6 h holds gave a Cramer-Rao sd of k21 of 0.21-0.69 % over seeds 0-4; this: <= 0.36 %.)
  solver: rk4
  dt: 4.0e-2
  t_end: 96.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, x2: 0}
  inputs:
    u: {kind: steps, levels: [0, 2], hold: [1, 3]}
