# The reference problem on a machine beyond the paper's ideal damper (docs/model.md,
# "Beyond the paper"): the gap jet's kinetic loss and a compressible oil column.  Every
# value not given here is the reference problem's (problems/reference.yaml).
name: machine
description: >
  The reference problem (paper values, breech target) with the kinetic loss of the
  gap jet (entrance ~0.5 + exit ~1.0) and a compressible 120 mm oil column of a
  mineral hydraulic oil (1.6 GPa at 0 bar, d beta / d p = 7).
model:
  kinetic_loss: 1.5                 # zeta: dp = C(h) q^n / A_p + zeta rho u^2 / 2
  bulk_modulus: 1.6 GPa             # beta0, tangent modulus at 0 bar (textbook mineral oil)
  bulk_modulus_slope: 7             # d beta / d p (Murnaghan)
  oil_column: 120 mm                # the oil column at stroke 0 (the 120 mm fixed block)
  oil_density: 870 kg/m^3
  oil_specific_heat: 1.9 kJ/(kg*K)
