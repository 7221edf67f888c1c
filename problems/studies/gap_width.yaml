# Paper Fig. 7: shock force under different throttle gap widths h (constant gap).
name: gap_width
description: Fig. 7, throttle gap width h
base: ../reference.yaml
vary:
  gap: [0.8 mm, 1.0 mm, 1.2 mm, 1.4 mm, 1.6 mm]
