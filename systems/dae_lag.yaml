name: dae_lag
description: >
  A mass on a linear spring behind an implicit nonlinear damper: a small semi-explicit index-1 DAE
  with a second-order state. The damper force F is given only implicitly by the velocity,
  F + c*F^3 = d*der(x) (a monotone cubic in F: one real root, found by Newton's method at every
  stage), so the simulator solves an algebraic block and the state vector holds x and der(x).
  Position x and force F are measured; the input u is a rising-and-falling force staircase.
  Written for the output-error refinement tests (a DAE whose algebraic equation is not explicit).
source: >
  Constructed example. Structure after the semi-explicit index-1 DAEs of K. E. Brenan,
  S. L. Campbell, L. R. Petzold, Numerical Solution of Initial-Value Problems in
  Differential-Algebraic Equations, SIAM, 1996, Sec. 1.2; all values chosen.
states: [x]
algebraic: [F]
inputs: [u]
outputs: {y1: x, y2: F}
constants:
  m: 1.0       # mass (chosen)
parameters:
  k: {guess: 3.0, bounds: [0, null], true: 4.0}      # spring stiffness
  d: {guess: 1.0, bounds: [0, null], true: 0.8}      # damper gain
  c: {guess: 0.2, bounds: [0, null], true: 0.5}      # damper cubic softening
equations:
  e1: m*der(x, 2) = u - k*x - F
  e2: F + c*F^3 = d*der(x)
simulation:
  # Steps of random level in [-2, 2] held 1-3 s, 12 s at dt = 0.01 (1200 samples).
  solver: rk4
  dt: 1.0e-2
  t_end: 12.0
  seed: 0
  snr_db: 50
  initial: {x: 0, der(x): 0, F: 0}
  inputs:
    u: {kind: steps, levels: [-2, 2], hold: [1.0, 3.0]}
