name: rlc_nonlinear
description: >
  Series R-L circuit driving a capacitor C shunted by a nonlinear (cubic) conductance
  i_g = g3*v^3: inductor current i, capacitor voltage v, source voltage u (known). Only the
  capacitor voltage is measured. With C known, R, L and g3 are globally identifiable from
  L C v'' + 3 L g3 v^2 v' + R C v' + R g3 v^3 + v = u.
source: >
  L. O. Chua, C. A. Desoer, E. S. Kuh, Linear and Nonlinear Circuits, McGraw-Hill, 1987, Ch. 7
  (second-order circuits with nonlinear resistors: state equations L i' = u - R i - v,
  C v' = i - g(v)); the cubic conductance g(v) = g3 v^3 and the values are chosen.
states: [i, v]
algebraic: [ig]
inputs: [u]
outputs: {y: v}
constants:
  C: 0.1       # F
parameters:
  R: {guess: 3.0, bounds: [0, null], true: 2.0}       # Ohm
  L: {guess: 0.35, bounds: [0, null], true: 0.5}      # H
  g3: {guess: 0.08, bounds: [0, null], true: 0.05}    # A/V^3
equations:
  e1: L*der(i) = u - R*i - v
  e2: C*der(v) = i - ig
  e3: ig = g3*v^3
simulation:
  # A pseudo-random binary source voltage (0 / 5 V, 0.4 s per bit) for 20 s, sampled at 200 Hz.
  solver: rk4
  dt: 5.0e-3
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {i: 0, v: 0}
  inputs:
    u: {kind: prbs, low: 0.0, high: 5.0, period: 0.4, register: 7}
