name: van_der_pol
description: >
  Unforced van der Pol oscillator x'' - mu (1 - x^2) x' + x = 0, written with the velocity v as a
  second state; only x is measured. Every term of the relation that carries mu vanishes at mu = 0,
  which is also a (trivial) zero of the residual if the x term is not kept fixed: the model guards
  an estimator against collapsing onto mu = 0. mu is globally identifiable.
source: >
  B. van der Pol, "On relaxation-oscillations", The London, Edinburgh and Dublin Philosophical
  Magazine 2(11), 1926, pp. 978-992; S. H. Strogatz, Nonlinear Dynamics and Chaos, 2nd ed.,
  Westview, 2015, Sec. 7.5, eq. (1) (written there as x'' + mu (x^2 - 1) x' + x = 0). mu chosen.
states: [x, v]
inputs: []
outputs: {y: x}
parameters:
  mu: {guess: 1.0, bounds: [0, null], true: 1.5}
equations:
  e1: der(x) = v
  e2: der(v) = mu*(1 - x^2)*v - x
simulation:
  # About four limit-cycle periods (T ~ 7.6 for mu = 1.5) from x = 2, 3000 samples.
  solver: rk4
  dt: 1.0e-2
  t_end: 30.0
  seed: 0
  snr_db: 50
  initial: {x: 2.0, v: 0}
