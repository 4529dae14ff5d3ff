name: lotka_volterra
description: >
  Lotka-Volterra predator-prey model with a known stocking (forcing) input u on the prey: prey x,
  predator z. Only the predator is counted (y = z); the prey is not measured. Eliminating x gives
  one second-order relation in y whose coefficients carry all four rates: the u term fixes d, so
  a, b, c, d are all (globally) identifiable.
source: >
  A. J. Lotka, Elements of Physical Biology, Williams & Wilkins, 1925; V. Volterra, "Fluctuations
  in the abundance of a species considered mathematically", Nature 118, 1926, pp. 558-560;
  J. D. Murray, Mathematical Biology I, 3rd ed., Springer, 2002, Sec. 3.1, eqs. (3.1)-(3.2).
  The additive stocking input u on the prey equation and all values are chosen here.
states: [x, z]
inputs: [u]
outputs: {y: z}
parameters:
  a: {guess: 0.4, bounds: [0, null], true: 0.6}    # prey growth rate
  b: {guess: 0.45, bounds: [0, null], true: 0.3}   # predation rate
  c: {guess: 1.1, bounds: [0, null], true: 0.8}    # predator death rate
  d: {guess: 0.3, bounds: [0, null], true: 0.4}    # predator growth per prey eaten
equations:
  e1: der(x) = a*x - b*x*z + u     # Murray (3.1) plus stocking
  e2: der(z) = -c*z + d*x*z        # Murray (3.2)
simulation:
  # Time in (dimensionless) years: a slow sinusoidal stocking over 60 time units, 3000 samples.
  solver: rk4
  dt: 2.0e-2
  t_end: 60.0
  seed: 0
  snr_db: 50
  initial: {x: 1.0, z: 1.5}
  inputs:
    u: {kind: sine, amplitude: 0.3, frequency: 0.04, offset: 0.3}
