# Paper Fig. 10: shock force under different impact velocities V0.
name: impact_velocity
description: Fig. 10, impact velocity V0 at h = 1.2 mm
base: ../reference.yaml
gap: 1.2 mm
vary:
  impact_velocity: [10 m/s, 12.5 m/s, 15 m/s, 17.5 m/s, 20 m/s]
