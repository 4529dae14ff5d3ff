name: sir_scaled
description: >
  SIR epidemic (susceptible S, infectious I as population fractions; the removed class does not
  feed back and is left out) observed through a scaled prevalence y = K I (an unknown reporting /
  population factor K). Eliminating S gives y y'' - y'^2 + (beta/K) (y^2 y' + gamma y^3) = 0:
  gamma and the combination beta/K are identifiable, beta and K separately are not (the scaling
  symmetry S -> lambda S, I -> lambda I, beta -> beta/lambda, K -> K/lambda leaves y unchanged).
source: >
  W. O. Kermack, A. G. McKendrick, Proc. R. Soc. Lond. A 115, 1927, pp. 700-721 (the SIR model);
  M. C. Eisenberg, S. L. Robertson, J. H. Tien, "Identifiability and estimation of multiple
  transmission pathways in cholera and waterborne disease", Journal of Theoretical Biology 324,
  2013, pp. 84-102 (SIR with y = kI: identifiable combinations); N. Tuncer, T. T. Le, "Structural
  and practical identifiability analysis of outbreak models", Mathematical Biosciences 299, 2018,
  pp. 1-18. Values chosen (time in days, R0 = beta/gamma = 2.5).
states: [S, I]
inputs: []
outputs: {y: K*I}
parameters:
  beta: {guess: 0.35, bounds: [0, null], true: 0.5}    # 1/day, transmission rate
  gamma: {guess: 0.14, bounds: [0, null], true: 0.2}   # 1/day, recovery rate
  K: {guess: 800.0, bounds: [0, null], true: 1000.0}   # reporting / population factor
equations:
  e1: der(S) = -beta*S*I
  e2: der(I) = beta*S*I - gamma*I
simulation:
  # One outbreak, 60 days sampled every 2.4 h (600 samples).
  solver: rk4
  dt: 1.0e-1
  t_end: 60.0
  seed: 0
  snr_db: 50
  initial: {S: 0.99, I: 0.01}
