name: pharm
description: >
  Pharmacokinetics of glucose oxidase: two two-compartment subsystems coupled by a saturable
  (Michaelis–Menten-like) elimination with a shared denominator kc*ka + kc*x2 + ka*x0; only x0 is
  measured. A hard io-equation benchmark (one output, four states, seven parameters).
source: >
  S. Demignot, D. Domurado, "Effect of prosthetic sugar groups on the pharmacokinetics of
  glucose-oxidase", Drug Design and Delivery 1(4) (1987) 333-348; in this form (with a2 in the
  second equation) the "Pharm" benchmark of StructuralIdentifiability.jl, R. Dong, C. Goodbrake,
  H. A. Harrington, G. Pogudin, "Differential elimination for dynamical models via projections
  with applications to structural identifiability", SIAM J. Appl. Algebra Geom. 7(1) (2023)
  194-235 (io-equations in 19.3 s there); Example 6.4 of H. Hong, A. Ovchinnikov, G. Pogudin,
  C. Yap, "Global identifiability of differential models", Comm. Pure Appl. Math. 73 (2020)
  1831-1879.
states: [x0, x1, x2, x3]
outputs: {y1: x0}
parameters:
  a1: {guess: 0.5, true: 0.4}
  a2: {guess: 0.3, true: 0.25}
  b1: {guess: 0.4, true: 0.35}
  b2: {guess: 0.2, true: 0.15}
  ka: {guess: 1.0, true: 1.2}
  kc: {guess: 1.0, true: 0.8}
  n: {guess: 0.5, true: 0.6}
equations:
  e1: der(x0) = a1*(x1 - x0) - ka*n*x0/(kc*ka + kc*x2 + ka*x0)
  e2: der(x1) = a2*(x0 - x1)
  e3: der(x2) = b1*(x3 - x2) - kc*n*x2/(kc*ka + kc*x2 + ka*x0)
  e4: der(x3) = b2*(x2 - x3)
