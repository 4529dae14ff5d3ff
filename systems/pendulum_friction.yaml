name: pendulum_friction
description: >
  A damped pendulum driven by a torque: angle theta, angular velocity w, gravity term
  -(g/l)*sin(theta), viscous friction -b*w, normalised torque input u. The angle is measured,
  the velocity is not. sin(theta) makes it non-polynomial: the polynomial twin introduces
  s = sin(theta) (differential: der(s) = c*der(theta)) and c = cos(theta) (algebraic:
  s^2 + c^2 = 1), as in Remark 1 of the R-PINN paper.
source: >
  S. H. Strogatz, "Nonlinear Dynamics and Chaos", 2nd ed., Westview Press 2015, Section 6.7
  (the damped driven pendulum); parameter values chosen (l about 1 m).
states: [theta, w]
inputs: [u]
outputs: {y: theta}
constants: {}
parameters:
  a: {guess: 5.0, bounds: [0, null], true: 9.81}    # g/l, 1/s^2
  b: {guess: 0.2, bounds: [0, null], true: 0.5}     # friction, 1/s
equations:
  e1: der(theta) = w
  e2: der(w) = -a*sin(theta) - b*w + u
faults:
  f_torque: e2   # actuator (torque) fault
  f_angle: y     # angle sensor fault
simulation:
  solver: rk4
  dt: 1.0e-3
  t_end: 10.0
  seed: 0
  snr_db: 50
  initial: {theta: 0.5, w: 0}
  inputs:
    u: {kind: sine, amplitude: 2.0, frequency: 0.3, offset: 0.0}
