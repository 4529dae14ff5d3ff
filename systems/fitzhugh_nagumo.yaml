name: fitzhugh_nagumo
description: >
  FitzHugh-Nagumo neuron model in the form and with the values of Ramsay et al. (2007):
  V' = c (V - V^3/3 + R), R' = -(V - a + b R)/c, a = b = 0.2, c = 3, V(0) = -1, R(0) = 1,
  t in [0, 20], 401 points in the source (400 here: rpinn samples t = 0 ... t_end - dt).
  Only the voltage V is measured; the recovery variable R is not. Every term of the relation
  carries b or c, so b = c = 0 zeroes it: the test case for an estimator that must not collapse
  onto a trivial solution. a, b, c are globally identifiable from V.
source: >
  R. FitzHugh, "Impulses and physiological states in theoretical models of nerve membrane",
  Biophysical Journal 1(6), 1961, pp. 445-466; J. S. Nagumo, S. Arimoto, S. Yoshizawa, Proc. IRE
  50, 1962, pp. 2061-2070; J. O. Ramsay, G. Hooker, D. Campbell, J. Cao, "Parameter estimation
  for differential equations: a generalized smoothing approach", J. R. Statist. Soc. B 69(5),
  2007, pp. 741-796, Sec. 1.1 (the FitzHugh-Nagumo equations, parameter values and design).
states: [V, R]
inputs: []
outputs: {y: V}
parameters:
  a: {guess: 0.3, bounds: [null, null], true: 0.2}
  b: {guess: 0.3, bounds: [0, null], true: 0.2}
  c: {guess: 2.0, bounds: [0, null], true: 3.0}
equations:
  e1: der(V) = c*(V - V^3/3 + R)
  e2: c*der(R) = -(V - a + b*R)
simulation:
  # Ramsay et al.'s design: t in [0, 20], sampled every 0.05 (400 samples).
  solver: rk4
  dt: 5.0e-2
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {V: -1.0, R: 1.0}
