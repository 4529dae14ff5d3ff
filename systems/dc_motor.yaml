name: dc_motor
description: >
  Series-wound DC electric motor driving an unknown load torque Tl: armature current I, speed w,
  motor torque Tm = Ka*I^2, shaft torque T. Voltage V is a known input; current, speed and torque
  are measured. The unknown load torque makes {e2, e4} just-determined, so structural redundancy
  is 2 and every MSO uses e1, e3 and the sensors only.
source: >
  E. Frisk, M. Krysander, D. Jung, "A toolbox for analysis and design of model based diagnosis
  systems", IFAC-PapersOnLine 50(1), 2017, pp. 3287-3293 (electric motor example; the Fault
  Diagnosis Toolbox's ElectricMotor model). In the source the resistance fault fR is
  multiplicative, I*(R + fR); rpinn faults are additive, so fR enters e1 as an additive term
  (a voltage-drop fault). Parameter values are chosen for a small motor.
states: [I, w]
algebraic: [T, Tm, Tl]
inputs: [V]
outputs: {yi: I, yw: w, yT: T}
constants:
  R: 1.0       # Ohm, armature resistance (chosen)
  L: 0.5       # H, armature inductance (chosen)
  J: 0.01      # kg*m^2, rotor inertia (chosen)
parameters:
  Ka: {guess: 0.05, bounds: [0, null], true: 0.1}   # motor constant (unknown)
  b: {guess: 0.05, bounds: [0, null], true: 0.1}    # N*m*s, viscous friction (unknown)
equations:
  e1: L*der(I) = V - R*I - Ka*I*w
  e2: Tm = Ka*I^2
  e3: J*der(w) = T - b*w
  e4: T = Tm - Tl
faults:
  fR: e1       # resistance fault (additive here)
  fi: yi       # current sensor fault
  fw: yw       # speed sensor fault
  fT: yT       # torque sensor fault
simulation:
  # Voltage steps and an unknown, slowly stepping load torque Tl (no equation determines Tl, so
  # it is given as a signal). Electrical time constant L/R = 0.5 s, mechanical J/b = 0.1 s.
  # See docs/simulation.md.
  solver: rk4
  dt: 1.0e-3
  t_end: 5.0
  seed: 0
  snr_db: 50
  initial: {I: 0, w: 0}
  inputs:
    V: {kind: steps, levels: [5, 20], hold: [0.3, 0.8]}
    Tl: {kind: steps, levels: [0, 0.2], hold: [0.5, 1.5]}
