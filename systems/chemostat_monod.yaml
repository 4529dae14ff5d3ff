name: chemostat_monod
description: >
  A chemostat with Monod growth: substrate s (unmeasured) fed at concentration sin, biomass x
  measured, the dilution rate D a known step input. The Monod rate mu*s/(K + s) is rational: its
  denominator is cleared (non-zero on s >= 0, K > 0). mu, K and the yield Y are all identifiable
  from the biomass alone.
source: >
  J. Monod, "La technique de culture continue: theorie et applications", Ann. Inst. Pasteur 79
  (1950) 390-410; H. L. Smith, P. Waltman, The Theory of the Chemostat, Cambridge University
  Press, 1995, ch. 1, eqs. (2.1). Values chosen (time in hours, concentrations in g/L).
states: [s, x]
inputs: [D]
outputs: {yx: x}
constants: {sin: 10.0}
parameters:
  mu: {guess: 0.6, bounds: [0, null], true: 0.8}   # maximal growth rate, 1/h
  K: {guess: 3.0, bounds: [0, null], true: 2.0}    # half-saturation constant, g/L
  Y: {guess: 0.3, bounds: [0, null], true: 0.5}    # yield, g biomass per g substrate
equations:
  e1: der(s) = D*(sin - s) - mu*s*x/(Y*(K + s))
  e2: der(x) = mu*s*x/(K + s) - D*x
simulation:
  solver: rk4
  # 80 h every 2.4 min; the dilution rate a slow sine between 0.1 and 0.6 /h. (Random dilution
  # steps, 0.2-0.4 /h over 40 h, gave a Cramer-Rao sd of K of 0.76-1.6 % over seeds 0-4: the
  # half-saturation constant shows only where the substrate is near K; the sine: 0.26 %.)
  dt: 0.04
  t_end: 80.0
  seed: 0
  snr_db: 50
  initial: {s: 5.0, x: 1.0}
  inputs:
    D: {kind: sine, amplitude: 0.25, frequency: 0.05, offset: 0.35}
  valid_region: ["s >= 0", "K + s > 0"]
