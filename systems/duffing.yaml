name: duffing
description: >
  Forced Duffing oscillator with a hardening cubic spring: displacement x, velocity v, known
  forcing u. Only the displacement is measured; the velocity is not. One relation
  y'' + delta y' + alpha y + beta y^3 = u; delta, alpha and beta are (globally) identifiable.
source: >
  G. Duffing, Erzwungene Schwingungen bei veraenderlicher Eigenfrequenz, Vieweg, 1918;
  I. Kovacic, M. J. Brennan (eds.), The Duffing Equation: Nonlinear Oscillators and their
  Behaviour, Wiley, 2011, Ch. 1, eq. (1.1) (x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t)),
  with the forcing gamma cos(omega t) replaced by a known input u. Values chosen (hardening, not chaotic).
states: [x, v]
inputs: [u]
outputs: {y: x}
parameters:
  delta: {guess: 0.3, bounds: [0, null], true: 0.2}    # damping
  alpha: {guess: 1.4, bounds: [0, null], true: 1.0}    # linear stiffness
  beta: {guess: 0.3, bounds: [0, null], true: 0.5}     # cubic stiffness
equations:
  e1: der(x) = v
  e2: der(v) = -delta*v - alpha*x - beta*x^3 + u
simulation:
  # Harmonic forcing at 0.2 Hz (omega ~ 1.26 rad/s, near resonance) for 40 s, 4000 samples.
  solver: rk4
  dt: 1.0e-2
  t_end: 40.0
  seed: 0
  snr_db: 50
  initial: {x: 0, v: 0}
  inputs:
    u: {kind: sine, amplitude: 1.0, frequency: 0.2}
