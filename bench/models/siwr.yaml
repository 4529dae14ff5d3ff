name: siwr
description: >
  SIWR cholera model: susceptible, infectious, water reservoir (bacteria), recovered; only a
  multiple k*I of the infectious compartment is measured.
source: >
  M. C. Eisenberg, S. L. Robertson, J. H. Tien, "Identifiability and estimation of multiple
  transmission pathways in cholera and waterborne disease", J. Theor. Biol. 324 (2013) 84-102;
  in this form a benchmark of StructuralIdentifiability.jl (R. Dong et al., SIAM J. Appl. Algebra
  Geom. 7 (2023)).
states: [S, I, W, R]
outputs: {y: k*I}
parameters:
  mu: {guess: 0.01, true: 0.01}
  bi: {guess: 0.3, true: 0.25}
  bw: {guess: 0.5, true: 0.4}
  a: {guess: 0.1, true: 0.05}
  gam: {guess: 0.2, true: 0.25}
  xi: {guess: 0.1, true: 0.08}
  k: {guess: 1.0, true: 0.9}
equations:
  e1: der(S) = mu - bi*S*I - bw*S*W - mu*S + a*R
  e2: der(I) = bw*S*W + bi*S*I - (gam + mu)*I
  e3: der(W) = xi*(I - W)
  e4: der(R) = gam*I - (mu + a)*R
