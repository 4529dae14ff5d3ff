name: llw1987
description: >
  The LLW1987 model: two first-order subsystems x1, x2 driven by the input u, combined
  bilinearly into the measured x3. Its identifiable functions are p1 + p3, p1*p3 and p2*p4:
  p1 and p3 are locally (not globally) identifiable, exchangeable as an unordered pair, and p2,
  p4 are not identifiable, only their product.
source: >
  Y. Lecourtier, F. Lamnabhi-Lagarrigue, E. Walter, "Volterra and generating power series
  approaches to identifiability testing", in E. Walter (ed.), Identifiability of Parametric
  Models, Pergamon, 1987, pp. 50-66; as written in the StructuralIdentifiability.jl tutorial
  "Globally Identifiable Functions" (find_identifiable_functions(LLW1987) = p1 + p3, p2*p4,
  p1*p3). Values chosen.
states: [x1, x2, x3]
inputs: [u]
outputs: {y: x3}
parameters:
  p1: {guess: 0.8, bounds: [0, null], true: 1.0}
  p2: {guess: 0.4, bounds: [0, null], true: 0.5}
  p3: {guess: 1.5, bounds: [0, null], true: 2.0}
  p4: {guess: 1.0, bounds: [0, null], true: 1.5}
equations:
  e1: der(x1) = -p1*x1 + p2*u
  e2: der(x2) = -p3*x2 + p4*u
  e3: der(x3) = -(p1 + p3)*x3 + (p4*x1 + p2*x2)*u
simulation:
  solver: rk4
  dt: 1.0e-2
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {x1: 0, x2: 0, x3: 0}
  inputs:
    u: {kind: sine, amplitude: 0.5, frequency: 0.2, offset: 1.0}
