name: rosenzweig_macarthur
description: >
  Predator-prey with logistic prey growth (carrying capacity 5) and a Holling type II functional
  response N/(1 + h N); only the predator is counted. The response is rational: its denominator
  is cleared (positive on N >= 0). r, h, e and m are all identifiable from the predator.
source: >
  M. L. Rosenzweig, R. H. MacArthur, "Graphical representation and stability conditions of
  predator-prey interactions", Am. Nat. 97 (1963) 209-223; C. S. Holling, "Some characteristics
  of simple types of predation and parasitism", Can. Entomol. 91 (1959) 385-398. Values chosen.
states: [N, P]
outputs: {yP: P}
parameters:
  r: {guess: 0.7, bounds: [0, null], true: 1.0}    # prey growth rate
  h: {guess: 0.7, bounds: [0, null], true: 0.5}    # handling time
  e: {guess: 0.3, bounds: [0, null], true: 0.5}    # conversion efficiency
  m: {guess: 0.3, bounds: [0, null], true: 0.2}    # predator mortality
equations:
  e1: der(N) = r*N*(1 - N/5) - N*P/(1 + h*N)
  e2: der(P) = e*N*P/(1 + h*N) - m*P
simulation:
  solver: rk4
  dt: 0.02
  t_end: 60.0
  seed: 0
  snr_db: 50
  initial: {N: 3.0, P: 1.0}
  valid_region: ["N >= 0", "1 + h*N > 0"]
