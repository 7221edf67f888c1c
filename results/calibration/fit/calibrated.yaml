# written by shockopt calibrate: the problem with the fitted values (SI)
name: machine_calibrated
description: machine with consistency, flow_index, pad_stiffness, pad_damping, kinetic_loss,
  bulk_modulus fitted to measured shots (shockopt calibrate); The reference problem
  (paper values, breech target) with the kinetic loss of the gap jet (entrance ~0.5
  + exit ~1.0) and a compressible 120 mm oil column of a mineral hydraulic oil (1.6
  GPa at 0 bar, d beta / d p = 7).
model:
  kinetic_loss: 1.2002511099175304
  bulk_modulus: 1900565665.7033367
  bulk_modulus_slope: 7
  oil_column: 120 mm
  oil_density: 870 kg/m^3
  oil_specific_heat: 1.9 kJ/(kg*K)
  consistency: 0.5815644771027338
  flow_index: 0.882405034444168
  pad_stiffness: 560003174.3933637
  pad_damping: 15051.043940434989
