name: seir_two_outputs
description: >
  SEIR epidemic model whose population size N is an unknown constant state (der(N) = 0); the
  infectious compartment I and the population N are measured. The loader clears the denominator N, so N is
  the initial of e1 and e2 (non-zero on the general component); a characteristic set without
  splitting kept N times the io-equation of y1 (issue 13).
source: >
  W. O. Kermack, A. G. McKendrick, Proc. R. Soc. A 115 (1927) 700-721 (SIR); SEIR as in
  G. Massonis, J. R. Banga, A. F. Villaverde, "Structural identifiability and observability of
  compartmental models of the COVID-19 pandemic", Annual Reviews in Control 51 (2021) 441-459,
  with N a state as in their models with a varying population.
states: [S, E, I, R, N]
outputs: {y1: I, y2: N}
parameters:
  beta: {guess: 0.5, true: 0.6}
  eps: {guess: 0.2, true: 0.25}
  gamma: {guess: 0.1, true: 0.15}
equations:
  e1: der(S) = -beta*S*I/N
  e2: der(E) = beta*S*I/N - eps*E
  e3: der(I) = eps*E - gamma*I
  e4: der(R) = gamma*I
  e5: der(N) = 0
