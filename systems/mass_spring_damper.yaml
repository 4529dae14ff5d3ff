name: mass_spring_damper
description: >
  A mass-spring-damper driven by a measured force F, only the velocity v measured (a
  velocity sensor, no position sensor). One second-order relation F' = m v'' + c v' + k v, affine
  in k and c (m known).
source: >
  K. Ogata, System Dynamics, 4th ed., Pearson Prentice Hall, 2004, ch. 3 (mechanical systems,
  eq. 3-2). Values chosen.
states: [p, v]
inputs: [F]
outputs: {yv: v}
constants: {m: 2.0}
parameters:
  k: {guess: 3.0, bounds: [0, null], true: 5.0}    # spring stiffness, N/m
  c: {guess: 0.2, bounds: [0, null], true: 0.4}    # damping, N*s/m
equations:
  e1: der(p) = v
  e2: m*der(v) = F - k*p - c*v
simulation:
  # a sine force near the natural frequency (0.25 Hz): 15 s at 200 Hz
  solver: rk4
  dt: 0.005
  t_end: 15.0
  seed: 0
  snr_db: 50
  initial: {p: 0.1, v: 0.0}
  inputs:
    F: {kind: sine, amplitude: 1.0, frequency: 0.7, offset: 0.0}
