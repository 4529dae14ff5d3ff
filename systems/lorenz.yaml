name: lorenz
description: >
  The Lorenz system with its classic chaotic parameters; only x is measured. Eliminating y and z
  gives one third-order relation in x; sigma, rho and beta are globally identifiable. A short
  record (3 time units, about three loops): the output-error cost of a chaotic record grows
  rougher with its length.
source: >
  E. N. Lorenz, "Deterministic nonperiodic flow", J. Atmos. Sci. 20 (1963) 130-141, eqs. (25)-(27)
  (sigma = 10, b = 8/3, r = 28).
states: [x, y, z]
outputs: {m: x}
parameters:
  sigma: {guess: 8.0, bounds: [0, null], true: 10.0}
  rho: {guess: 20.0, bounds: [0, null], true: 28.0}
  beta: {guess: 2.0, bounds: [0, null], true: 2.6667}
equations:
  e1: der(x) = sigma*(y - x)
  e2: der(y) = x*(rho - z) - y
  e3: der(z) = x*y - beta*z
simulation:
  solver: rk4
  dt: 0.002
  t_end: 3.0
  seed: 0
  snr_db: 50
  initial: {x: 1.0, y: 1.0, z: 20.0}
