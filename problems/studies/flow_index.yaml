# Paper Fig. 9: shock force under different flow indexes n (K = 0.55 Pa s^n kept).
name: flow_index
description: Fig. 9, flow index n at h = 1.2 mm (K = 0.55 Pa s^n)
base: ../reference.yaml
gap: 1.2 mm
vary:
  flow_index: [0.8, 0.85, 0.9, 0.95, 1.0]
