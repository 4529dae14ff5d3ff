name: lotka_volterra
description: >
  Lotka-Volterra predator-prey model with a forcing input on the prey; only the prey is measured.
source: >
  A. J. Lotka, "Elements of Physical Biology", 1925; V. Volterra, 1926. In this form (forcing u on
  the prey, y = x1) the introductory example of StructuralIdentifiability.jl and of R. Dong,
  C. Goodbrake, H. Harrington, G. Pogudin, "Differential elimination for dynamical models via
  projections with applications to structural identifiability", SIAM J. Appl. Algebra Geom. 7 (2023).
states: [x1, x2]
inputs: [u]
outputs: {y: x1}
parameters:
  a: {guess: 1.0, true: 1.1}
  b: {guess: 0.5, true: 0.4}
  c: {guess: 1.0, true: 0.9}
  d: {guess: 0.5, true: 0.3}
equations:
  e1: der(x1) = a*x1 - b*x1*x2 + u
  e2: der(x2) = -c*x2 + d*x1*x2
