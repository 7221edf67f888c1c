# One machined part for nine operating scenarios (issue 9): the oil consistency K
# (temperature) and the pad stiffness (batch) each 10 % either way, worst-case fit.
# The impact velocity is set per shot on the stand (14-16 m/s), so it is chosen for
# every scenario; the part is one.  The design solves the nominal values first
# (profile transcription), then the shared part in the reduced space (shooting).
name: robust
description: >
  Reference target and values; K x {0.9, 1.0, 1.1} times pad stiffness x {0.9, 1.0, 1.1},
  one shared profile h(s), the impact velocity per shot, worst scenario's nrmse minimized.
solver:
  transcription: profile
  profile_knots: 40
design:
  robust: worst
  free:
    impact_velocity: {min: 14 m/s, max: 16 m/s}
  per_shot: [impact_velocity]
scenarios:
  grid:
    consistency: [0.9, 1.0, 1.1]
    pad_stiffness: [0.9, 1.0, 1.1]
