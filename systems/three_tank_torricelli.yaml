name: three_tank_torricelli
description: >
  The three-tank benchmark (DTS200 rig): tanks T1, T3, T2 in a row, pumps Q1 into T1 and Q2 into
  T2, Torricelli flows through the connecting pipes, T1 -> T3 with az1*Sn*sqrt(2*g*(h1 - h3)),
  T3 -> T2 with az3*Sn*sqrt(2*g*(h3 - h2)), and the outflow of T2 with az2*Sn*sqrt(2*g*h2). Only
  the level h1 is measured (with more level sensors the model has up to 18 MSO sets, and those
  that eliminate two levels through the roots give relations of 10^4-10^5 terms, too slow for
  a bundled example); the one ARR is of order 3 in y1. The square roots make the model non-polynomial: rpinn derives its
  ARRs from the polynomial twin (one algebraic variable per root, docs/polynomialisation.md).
  Time is in minutes, the pump inputs are level rates u = 60*Q/A (m/min) and each flow
  coefficient is k = 60*az*Sn*sqrt(2*g)/A (A = 0.0154 m^2, Sn = 5e-5 m^2, g = 9.81 m/s^2). The
  operating order h1 > h3 > h2 > 0 is the benchmark's and fixes the direction of the flows.
source: >
  J. Lunze, "Laboratory three tanks system - benchmark for the reconfiguration problem",
  Tech. report, TU Hamburg-Harburg, 1998; B. Heiming, J. Lunze, "Definition of the three-tank
  benchmark problem for controller reconfiguration", Proc. European Control Conference 1999
  (A = 0.0154 m^2, Sn = 5e-5 m^2, outflow coefficients az of about 0.5; the values here are
  chosen within that range).
states: [h1, h3, h2]
inputs: [u1, u2]
outputs: {y1: h1}
constants: {}
parameters:
  k1: {guess: 0.3, bounds: [0, null], true: 0.4314}    # 60*az1*Sn*sqrt(2*g)/A, az1 = 0.5 (T1 -> T3)
  k3: {guess: 0.3, bounds: [0, null], true: 0.3883}    # 60*az3*Sn*sqrt(2*g)/A, az3 = 0.45 (T3 -> T2)
  k2: {guess: 0.3, bounds: [0, null], true: 0.5177}    # 60*az2*Sn*sqrt(2*g)/A, az2 = 0.6 (T2 outlet)
equations:
  e1: der(h1) = u1 - k1*sqrt(h1 - h3)
  e2: der(h3) = k1*sqrt(h1 - h3) - k3*sqrt(h3 - h2)
  e3: der(h2) = u2 + k3*sqrt(h3 - h2) - k2*sqrt(h2)
faults:
  f_leak1: e1   # leak in tank 1
  f_clog: e2    # clogged pipe T1 -> T3 (seen in tank 3's balance)
  f_h1: y1      # level sensor of tank 1
simulation:
  # time in minutes; pump flows Q in [0.3, 0.45]e-4 m^3/s, i.e. u = 60*Q/A in [0.117, 0.175] m/min
  solver: rk4
  # 45 min every 1.35 s (2000 samples); 30 min every 0.6 s gave a Cramer-Rao sd of k3 of 0.62 %
  # (so a 1 % error on one seed in ten), 45 min: 0.30 %.
  dt: 0.0225
  t_end: 45.0
  seed: 0
  snr_db: 50
  initial: {h1: 0.52, h3: 0.42, h2: 0.32}
  inputs:
    # smooth pump schedules (no jumps to mask: the ARR is of order 3 in y1)
    u1: {kind: sine, amplitude: 0.029, frequency: 0.05, offset: 0.146}
    u2: {kind: sine, amplitude: 0.029, frequency: 0.03, offset: 0.146, phase: 1.0}
  valid_region: ["h1 - h3 >= 0", "h3 - h2 >= 0", "h2 >= 0"]
