# Paper Fig. 11: shock force under different shock masses m_v + m_f (split ratio kept).
name: shock_mass
description: Fig. 11, shock mass m_v + m_f at h = 1.2 mm (moving/fixed ratio kept)
base: ../reference.yaml
gap: 1.2 mm
vary:
  shock_mass: [4900 kg, 5900 kg, 6900 kg, 7900 kg, 8900 kg]
