name: bergman_minimal
description: >
  Bergman's minimal model of glucose kinetics: plasma glucose G (measured) and remote insulin
  action X (unmeasured), driven by the plasma insulin I (a known input), basal levels Gb, Ib
  known. One second-order relation in G; p1, p2, p3 globally identifiable.
source: >
  R. N. Bergman, Y. Z. Ider, C. R. Bowden, C. Cobelli, "Quantitative estimation of insulin
  sensitivity", Am. J. Physiol. 236 (1979) E667-E677, eqs. (1)-(2) (glucose in mg/dL, insulin in
  uU/mL, time in min; parameter values of the order reported there).
states: [G, X]
inputs: [I]
outputs: {yG: G}
constants: {Gb: 90.0, Ib: 10.0}
parameters:
  p1: {guess: 0.05, bounds: [0, null], true: 0.03}      # glucose effectiveness, 1/min
  p2: {guess: 0.01, bounds: [0, null], true: 0.02}      # remote insulin decay, 1/min
  p3: {guess: 1.0e-5, bounds: [0, null], true: 1.3e-5}  # insulin action gain, 1/(min^2 uU/mL)
equations:
  e1: der(G) = -(p1 + X)*G + p1*Gb
  e2: der(X) = -p2*X + p3*(I - Ib)
simulation:
  # 6 h sampled every 12 s (1800 samples) with a slow insulin oscillation around 50 uU/mL.
  # (3 h every 6 s gave a Cramer-Rao sd of p2 of 1.06 %, no estimator could be within 1 % on
  # every seed; 6 h: 0.27 %, bench/learning_zoo.py prints the bound per model.)
  solver: rk4
  dt: 0.2
  t_end: 360.0
  seed: 0
  snr_db: 50
  initial: {G: 250.0, X: 0.0}
  inputs:
    I: {kind: sine, amplitude: 40.0, frequency: 0.01, offset: 50.0}
