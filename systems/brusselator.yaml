name: brusselator
description: >
  The Brusselator, an autocatalytic reaction scheme with a limit cycle: species x and y, feed a,
  conversion b. Only x is measured; eliminating y gives one second-order relation in x in which
  a and b enter linearly (both globally identifiable).
source: >
  I. Prigogine, R. Lefever, "Symmetry breaking instabilities in dissipative systems. II",
  J. Chem. Phys. 48 (1968) 1695-1700; S. H. Strogatz, Nonlinear Dynamics and Chaos, 2nd ed.,
  Westview, 2015, Exercise 7.3.2 (dimensionless form). Values chosen (b > 1 + a^2: a limit cycle).
states: [x, y]
outputs: {m: x}
parameters:
  a: {guess: 0.7, bounds: [0, null], true: 1.0}
  b: {guess: 2.0, bounds: [0, null], true: 2.5}
equations:
  e1: der(x) = a - (b + 1)*x + x**2*y
  e2: der(y) = b*x - x**2*y
simulation:
  # dimensionless time, autonomous (no input), 2000 samples
  solver: rk4
  dt: 0.01
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {x: 1.0, y: 1.0}
