name: crn
description: >
  Chemical reaction network (mass-action kinetics) with 6 species; species x3 and x2 are measured.
source: >
  H. Hong, A. Ovchinnikov, G. Pogudin, C. Yap, "SIAN: software for structural identifiability
  analysis of ODE models", Bioinformatics 35(16) (2019) 2873-2874 (the "chemical reaction network"
  example, after C. Conradi, D. Flockerzi, J. Raisch, "Multistationarity in the activation of a MAPK",
  Math. Biosci. 211 (2008) 105-131).
states: [x1, x2, x3, x4, x5, x6]
outputs: {y1: x3, y2: x2}
parameters:
  k1: {guess: 1.0, true: 1.0}
  k2: {guess: 0.5, true: 0.5}
  k3: {guess: 0.3, true: 0.3}
  k4: {guess: 0.2, true: 0.2}
  k5: {guess: 0.4, true: 0.4}
  k6: {guess: 0.6, true: 0.6}
equations:
  e1: der(x1) = -k1*x1*x2 + k2*x4 + k4*x6
  e2: der(x2) = -k1*x1*x2 + k2*x4 + k3*x4
  e3: der(x3) = k3*x4 + k5*x6 - k6*x3*x5
  e4: der(x4) = k1*x1*x2 - k2*x4 - k3*x4
  e5: der(x5) = k4*x6 + k5*x6 - k6*x3*x5
  e6: der(x6) = -k4*x6 - k5*x6 + k6*x3*x5
