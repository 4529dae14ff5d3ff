name: three_tank
description: >
  Three tanks in series (levels p1, p2, p3) joined by valves, fed by an unmeasured inflow q0 into
  tank 1 that is measured by a flow sensor; flows q1, q2 between the tanks and q3 out of tank 3.
  Sensors on the level p1, the flow q2 and the inflow q0. The Frisk et al. formulation: structural
  redundancy 2, six MSO sets. q0 is an unknown algebraic variable (it has no defining equation, only
  its sensor), so simulating this model needs q0 to be supplied as a signal.
source: >
  E. Frisk, M. Krysander, D. Jung, "A toolbox for analysis and design of model based diagnosis
  systems", IFAC-PapersOnLine 50(1), 2017, pp. 3287-3293 (three-tank example; the Fault Diagnosis
  Toolbox's ThreeTank model). Valve resistances Rv1-Rv3 and tank capacitances CT1-CT3 are symbols
  there; the values here are chosen for a laboratory-sized rig. Faults fV1-fV3 (valves) and
  fT1-fT3 (tank leakages) enter their equations additively, as in the source.
states: [p1, p2, p3]
algebraic: [q0, q1, q2, q3]
inputs: []
outputs: {y1: p1, y2: q2, y3: q0}
constants:
  Rv1: 1.0     # valve 1 resistance (chosen)
  Rv2: 1.0     # valve 2 resistance (chosen)
  Rv3: 1.0     # valve 3 (outlet) resistance (chosen)
  CT1: 1.0     # tank 1 capacitance (chosen)
  CT2: 1.0     # tank 2 capacitance (chosen)
parameters:
  CT3: {guess: 1.0, bounds: [0, null], true: 2.0}   # tank 3 capacitance (unknown here)
equations:
  e1: q1 = (p1 - p2)/Rv1
  e2: q2 = (p2 - p3)/Rv2
  e3: q3 = p3/Rv3
  e4: der(p1) = (q0 - q1)/CT1
  e5: der(p2) = (q1 - q2)/CT2
  e6: der(p3) = (q2 - q3)/CT3
faults:
  fV1: e1
  fV2: e2
  fV3: e3
  fT1: e4
  fT2: e5
  fT3: e6
simulation:
  # The unmeasured inflow q0 (no equation determines it) is given as a random staircase; its
  # sensor y3 measures it. Tank time constants are about 1-2 s. See docs/simulation.md.
  solver: rk4
  dt: 1.0e-2
  t_end: 20.0
  seed: 0
  snr_db: 50
  initial: {p1: 0, p2: 0, p3: 0}
  inputs:
    q0: {kind: steps, levels: [0.5, 2.0], hold: [2.0, 5.0]}
