name: kinetics_abc
description: >
  Consecutive first-order (mass-action) reactions A -> B -> C with rate constants k1, k2 in a
  vessel fed with A at a known, scheduled rate u. Only the intermediate B is measured
  (concentrations of A and C are not). The relation y'' + (k1 + k2) y' + k1 k2 y = k1 u
  gives k1 from the feed term and then k2: both globally identifiable (without the feed only
  {k1, k2} as a set, i.e. locally).
source: >
  O. Levenspiel, Chemical Reaction Engineering, 3rd ed., Wiley, 1999, Ch. 3, "Irreversible
  reactions in series" (A -> R -> S, first order); N. M. Rodiguin, E. N. Rodiguina, Consecutive
  Chemical Reactions, Van Nostrand, 1964. The feed u of A and all values are chosen (time in min).
states: [A, B, C]
inputs: [u]
outputs: {y: B}
parameters:
  k1: {guess: 0.8, bounds: [0, null], true: 0.5}    # 1/min, A -> B
  k2: {guess: 0.12, bounds: [0, null], true: 0.2}   # 1/min, B -> C
equations:
  e1: der(A) = -k1*A + u
  e2: der(B) = k1*A - k2*B
  e3: der(C) = k2*B
simulation:
  # A dosing schedule (piecewise-constant feed of A) over two hours, sampled every 3 s.
  solver: rk4
  dt: 5.0e-2
  t_end: 120.0
  seed: 0
  snr_db: 50
  initial: {A: 0, B: 0, C: 0}
  inputs:
    u: {kind: piecewise, times: [0, 10, 25, 40, 60, 70, 90, 105], values: [1.0, 0.2, 0.8, 0.0, 1.2, 0.4, 0.0, 0.6]}
