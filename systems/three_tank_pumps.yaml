name: three_tank_pumps
description: >
  Three-tank benchmark in the DTS200 arrangement: tanks T1 and T2 are fed by two pumps (known
  flows u1, u2, stepped), the middle tank T3 is connected to T1 (flow q13) and T2 (q32), and T2
  drains to the outside (q20). Levels h1 and h2 are measured, the middle level h3 is not. The
  valve laws are linearised (laminar, q = k*dh) to keep the model polynomial. Structural redundancy
  1 beyond the states: two relations, all of k13, k32, k20 identifiable.
source: >
  B. Heiming, J. Lunze, "Definition of the three-tank benchmark problem for controller
  reconfiguration", Proc. European Control Conference, 1999 (the Amira DTS200 three-tank system:
  A h1' = Q1 - Q13, A h3' = Q13 - Q32, A h2' = Q2 + Q32 - Q20); the Torricelli (square-root) valve
  laws are replaced here by linear ones, q = k*(level difference). A = 154 cm^2 is the DTS200 tank
  section; the valve coefficients are chosen (levels in cm, flows in cm^3/s).
states: [h1, h2, h3]
algebraic: [q13, q32, q20]
inputs: [u1, u2]
outputs: {y1: h1, y2: h2}
constants:
  A: 154.0        # cm^2, tank cross-section (DTS200)
parameters:
  k13: {guess: 1.4, bounds: [0, null], true: 1.0}    # cm^2/s, valve T1-T3
  k32: {guess: 0.5, bounds: [0, null], true: 0.8}    # cm^2/s, valve T3-T2
  k20: {guess: 1.8, bounds: [0, null], true: 1.2}    # cm^2/s, outlet of T2
equations:
  e1: q13 = k13*(h1 - h3)
  e2: q32 = k32*(h3 - h2)
  e3: q20 = k20*h2
  e4: A*der(h1) = u1 - q13
  e5: A*der(h3) = q13 - q32
  e6: A*der(h2) = u2 + q32 - q20
simulation:
  # Two independent pump staircases over 25 minutes, sampled every 0.5 s (3000 samples);
  # tank time constants A/k ~ 100-200 s.
  solver: rk4
  dt: 0.5
  t_end: 1500.0
  seed: 0
  snr_db: 50
  initial: {h1: 0, h2: 0, h3: 0}
  inputs:
    u1: {kind: steps, levels: [10, 35], hold: [100, 250]}
    u2: {kind: steps, levels: [0, 25], hold: [150, 300]}
