name: cstr_arrhenius
description: >
  A non-isothermal continuous stirred-tank reactor with an exothermic first-order reaction
  A -> B: concentration CA (mol/L), reactor temperature T (K), coolant temperature Tc0 + v (K;
  the input v is its deviation from Tc0 = 300 K). The rate constant follows Arrhenius,
  k(T) = kr*exp(-ER*(1/T - 1/Tr)), written around the reference temperature Tr = 350 K
  (kr = k0*exp(-ER/Tr) = 7.2e10*exp(-25) ~ 1.0 /min). Only T is measured, as its deviation
  y = T - Tr (CA is not: with CA measured too, the MSO that eliminates T through the exponential
  gives a relation of some 10^5 terms). The exponential makes it non-polynomial: the twin
  introduces one differential variable e = exp(...) with T^2*der(e) = ER*e*der(T). The one ARR
  is of order 3 in y; at 50 dB the thermal runaway of the default record needs transient zones
  (docs/fdi.md), with which it detects f_T from 0.18 K and f_cool from 2.6 K/min.
  The learned parameters are the activation temperature ER and the heat-transfer rate h; kr is
  known: a factor in front of exp() is not identifiable from the ARRs, because der(e) = e*G'
  defines e = exp(g) only up to a constant factor (docs/polynomialisation.md, Limits).
source: >
  D. E. Seborg, T. F. Edgar, D. A. Mellichamp, F. J. Doyle, "Process Dynamics and Control",
  4th ed., Wiley 2016, Example 2.5 and Section 2.4.5 (the exothermic CSTR: q = 100 L/min,
  V = 100 L, CAf = 1 mol/L, Tf = 350 K, k0 = 7.2e10 /min, E/R = 8750 K, -dH = 5e4 J/mol,
  rho = 1000 g/L, Cp = 0.239 J/(g K), UA = 5e4 J/(min K)). Time in minutes.
states: [CA, T]
inputs: [v]
outputs: {y: T - Tr}
constants:
  qV: 1.0        # q/V, 1/min
  kr: 1.0        # rate constant at Tr, 1/min (k0*exp(-ER/Tr))
  CAf: 1.0       # mol/L
  Tf: 350.0      # K
  Tr: 350.0      # K, reference temperature
  Tc0: 300.0     # K, nominal coolant temperature
  J: 209.2050209 # -dH/(rho*Cp), K L/mol
parameters:
  ER: {guess: 8000.0, bounds: [1000, 20000], true: 8750.0}   # activation temperature E/R, K
  h: {guess: 1.0, bounds: [0, null], true: 2.092}     # UA/(V*rho*Cp), 1/min
equations:
  e1: der(CA) = qV*(CAf - CA) - kr*exp(-ER*(1/T - 1/Tr))*CA
  e2: der(T) = qV*(Tf - T) + J*kr*exp(-ER*(1/T - 1/Tr))*CA - h*(T - Tc0 - v)
faults:
  # Sizes of the example (bench/fdi_zoo.py, 50 dB; docs/fdi.md, "Transient zones"): f_T 11.6 K, f_cool
  # 10.5 K/min, f_feed 0.24 mol/(L min). f_feed reaches the measured temperature only through the reaction
  # term: at the zoo's scale rule (0.030) its effect stays below 1.3 noise sigma, which no threshold can see;
  # it is detected from 0.12 (base record), so the example uses 0.24.
  f_feed: e1     # feed concentration fault
  f_cool: e2     # cooling fault (fouling)
  f_T: y         # temperature sensor fault
simulation:
  solver: rk4
  dt: 1.0e-3
  t_end: 10.0
  seed: 0
  snr_db: 50
  initial: {CA: 0.5, T: 350.0}
  inputs:
    v: {kind: sine, amplitude: 2.5, frequency: 0.3, offset: -0.5}
  valid_region: ["T > 0"]
