name: seir
description: >
  SEIR epidemic model with a known population size N; the infectious compartment I is measured.
  The names S, E, I, N, beta, gamma are also names of sympy objects; rpinn must not confuse them.
source: >
  W. O. Kermack, A. G. McKendrick, Proc. R. Soc. A 115 (1927) 700-721 (SIR); SEIR as in
  G. Massonis, J. R. Banga, A. F. Villaverde, "Structural identifiability and observability of
  compartmental models of the COVID-19 pandemic", Annual Reviews in Control 51 (2021) 441-459.
states: [S, E, I, R]
outputs: {y: I}
constants:
  N: 1000.0
parameters:
  beta: {guess: 0.5, true: 0.6}
  eps: {guess: 0.2, true: 0.25}
  gamma: {guess: 0.1, true: 0.15}
equations:
  e1: der(S) = -beta*S*I/N
  e2: der(E) = beta*S*I/N - eps*E
  e3: der(I) = eps*E - gamma*I
  e4: der(R) = gamma*I
