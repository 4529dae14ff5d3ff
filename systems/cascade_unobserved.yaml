name: cascade_unobserved
description: >
  Two tanks in cascade: the measured first tank x1 (input u, outflow rate a) drains into an
  unmeasured second tank x2 (outflow rate c) that does not feed back. x2 is determined by its own
  equation and never reaches the output, so c appears in no ARR and is not identifiable; a is
  (globally) identifiable from y' + a y = u.
source: >
  C. Cobelli, J. J. DiStefano III, "Parameter and structural identifiability concepts and
  ambiguities: a critical review and analysis", American Journal of Physiology 239(1), 1980,
  pp. R7-R24 (parameters of compartments not output-connectable are unidentifiable); K. Godfrey,
  Compartmental Models and Their Application, Academic Press, 1983. Values chosen.
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters:
  a: {guess: 0.5, bounds: [0, null], true: 0.8}
  c: {guess: 0.5, bounds: [0, null], true: 0.3}
equations:
  e1: der(x1) = -a*x1 + u
  e2: der(x2) = a*x1 - c*x2
simulation:
  solver: rk4
  dt: 1.0e-2
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, x2: 0}
  inputs:
    u: {kind: prbs, low: 0, high: 1, period: 1.0, register: 7}
