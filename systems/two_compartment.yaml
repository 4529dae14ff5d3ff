name: two_compartment
description: >
  Linear two-compartment pharmacokinetic model: drug amount x1 in the central compartment (dosed
  by the input u and measured, y = x1) exchanging with a peripheral compartment x2; elimination
  from compartment 1 at rate a01, transfer rates a21 (1 -> 2) and a12 (2 -> 1), all unknown.
  One MSO, the input-output equation y'' + (a01 + a21 + a12) y' + a01*a12 y = u' + a12 u.
source: >
  R. Bellman, K. J. Astrom, "On structural identifiability", Mathematical Biosciences 7(3-4), 1970,
  pp. 329-339 (the two-compartment example); K. Godfrey, Compartmental Models and Their
  Application, Academic Press, 1983. The true rate values are chosen.
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters:
  a01: {guess: 0.1, bounds: [0, null], true: 0.2}   # 1/h, elimination from compartment 1
  a12: {guess: 0.1, bounds: [0, null], true: 0.3}   # 1/h, transfer 2 -> 1
  a21: {guess: 0.1, bounds: [0, null], true: 0.5}   # 1/h, transfer 1 -> 2
equations:
  e1: der(x1) = -(a01 + a21)*x1 + a12*x2 + u
  e2: der(x2) = a21*x1 - a12*x2
simulation:
  # Time in hours: a pseudo-random binary dosing u (LFSR, 2 h per bit) over two days.
  # See docs/simulation.md.
  solver: rk4
  dt: 1.0e-2
  t_end: 48.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, x2: 0}
  inputs:
    u: {kind: prbs, low: 0, high: 1, period: 2.0, register: 7}
