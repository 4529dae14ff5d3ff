name: two_compartment_leaks
description: >
  Linear two-compartment model with elimination from both compartments (a01 from the central
  compartment x1, a02 from the peripheral x2), transfer rates a21 (1 -> 2) and a12 (2 -> 1),
  input and measurement in compartment 1. The input-output equation
  y'' + (a01 + a21 + a02 + a12) y' + ((a01 + a21)(a02 + a12) - a12 a21) y = u' + (a02 + a12) u
  identifies only a01 + a21, a02 + a12 and a12*a21: no rate is identifiable by itself.
source: >
  C. Cobelli, J. J. DiStefano III, "Parameter and structural identifiability concepts and
  ambiguities: a critical review and analysis", American Journal of Physiology 239(1), 1980,
  pp. R7-R24 (the two-compartment model with two elimination paths); K. Godfrey, Compartmental
  Models and Their Application, Academic Press, 1983, Ch. 6. Values chosen.
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters:
  a01: {guess: 0.1, bounds: [0, null], true: 0.2}
  a02: {guess: 0.1, bounds: [0, null], true: 0.1}
  a12: {guess: 0.1, bounds: [0, null], true: 0.3}
  a21: {guess: 0.1, bounds: [0, null], true: 0.5}
equations:
  e1: der(x1) = -(a01 + a21)*x1 + a12*x2 + u
  e2: der(x2) = a21*x1 - (a02 + a12)*x2
simulation:
  solver: rk4
  dt: 1.0e-2
  t_end: 48.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, x2: 0}
  inputs:
    u: {kind: prbs, low: 0, high: 1, period: 2.0, register: 7}
