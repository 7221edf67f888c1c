# written by shockopt calibrate: the problem with the fitted values (SI)
name: machine_calibrated
description: machine with consistency, flow_index, pad_stiffness, pad_damping, kinetic_loss,
  bulk_modulus fitted to measured shots (shockopt calibrate); The reference problem
  (paper values, breech target) with the kinetic loss of the gap jet (entrance ~0.5
  + exit ~1.0) and a compressible 120 mm oil column of a mineral hydraulic oil (1.6
  GPa at 0 bar, d beta / d p = 7).
model:
  kinetic_loss: 1.2002292619639785
  bulk_modulus: 1900574172.1270938
  bulk_modulus_slope: 7
  oil_column: 120 mm
  oil_density: 870 kg/m^3
  oil_specific_heat: 1.9 kJ/(kg*K)
  consistency: 0.581028190658566
  flow_index: 0.8824747813021449
  pad_stiffness: 560001340.4436108
  pad_damping: 15050.23934576878
