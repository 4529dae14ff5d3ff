name: fitzhugh_nagumo
description: >
  FitzHugh-Nagumo neuron model; only the membrane potential V is measured.
source: >
  R. FitzHugh, "Impulses and physiological states in theoretical models of nerve membrane",
  Biophys. J. 1 (1961) 445-466; in this form (parameters a, b, c) the benchmark of J. O. Ramsay,
  G. Hooker, D. Campbell, J. Cao, "Parameter estimation for differential equations: a generalized
  smoothing approach", J. R. Stat. Soc. B 69 (2007) 741-796.
states: [V, Rv]
outputs: {y: V}
parameters:
  a: {guess: 0.2, true: 0.2}
  b: {guess: 0.2, true: 0.2}
  c: {guess: 3.0, true: 3.0}
equations:
  e1: der(V) = c*(V - V^3/3 + Rv)
  e2: der(Rv) = -(V - a + b*Rv)/c
