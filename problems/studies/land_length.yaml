# Paper Fig. 8: shock force under different core-shaft land (throttle) lengths L.
name: land_length
description: Fig. 8, core-shaft land length L at h = 1.2 mm
base: ../reference.yaml
gap: 1.2 mm
vary:
  land_length: [60 mm, 80 mm, 100 mm, 120 mm, 140 mm]
