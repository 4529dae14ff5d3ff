name: hiv
description: >
  HIV infection with immune response (CTL precursors w and effectors z), 5 states, w and z measured.
source: >
  D. Wodarz, M. A. Nowak, "Specific therapy regimes could lead to long-term immunological control of
  HIV", PNAS 96 (1999) 14464-14469; in this form the "HIV" example of H. Hong, A. Ovchinnikov,
  G. Pogudin, C. Yap, "Global identifiability of differential models", Comm. Pure Appl. Math. 73
  (2020) 1831-1879, and of SIAN / StructuralIdentifiability.jl.
states: [x, yi, v, w, z]
outputs: {y1: w, y2: z}
parameters:
  lm: {guess: 1.0, true: 1.0}
  d: {guess: 0.1, true: 0.1}
  beta: {guess: 0.5, true: 0.5}
  a: {guess: 0.2, true: 0.2}
  k: {guess: 1.0, true: 1.0}
  u: {guess: 0.3, true: 0.3}
  c: {guess: 0.5, true: 0.5}
  q: {guess: 0.4, true: 0.4}
  b: {guess: 0.1, true: 0.1}
  h: {guess: 0.2, true: 0.2}
equations:
  e1: der(x) = lm - d*x - beta*x*v
  e2: der(yi) = beta*x*v - a*yi
  e3: der(v) = k*yi - u*v
  e4: der(w) = c*x*yi*w - c*q*yi*w - b*w
  e5: der(z) = c*q*yi*w - h*z
