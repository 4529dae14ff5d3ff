name: goodwin
description: >
  Goodwin oscillator (gene regulation with negative feedback), 4 states, only x1 measured.
  The rational right-hand sides are written as printed; rpinn clears the denominators.
source: >
  B. C. Goodwin, "Oscillatory behavior in enzymatic control processes", Adv. Enzyme Regul. 3 (1965)
  425-438; in this form the benchmark "Goodwin oscillator" of H. Hong, A. Ovchinnikov, G. Pogudin,
  C. Yap, "SIAN: software for structural identifiability analysis of ODE models", Bioinformatics
  35(16) (2019) 2873-2874, and of StructuralIdentifiability.jl.
states: [x1, x2, x3, x4]
outputs: {y: x1}
parameters:
  b: {guess: 0.5, true: 0.6}
  c: {guess: 1.0, true: 1.2}
  alpha: {guess: 1.0, true: 0.9}
  beta: {guess: 0.5, true: 0.4}
  gama: {guess: 1.0, true: 1.1}
  delta: {guess: 0.5, true: 0.7}
  sigma: {guess: 0.5, true: 0.3}
equations:
  e1: der(x1) = -b*x1 + 1/(c + x4)
  e2: der(x2) = alpha*x1 - beta*x2
  e3: der(x3) = gama*x2 - delta*x3
  e4: der(x4) = sigma*x4*(gama*x2 - delta*x3)/x3
