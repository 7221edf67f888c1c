# One machined part for nine operating scenarios (issue 9): the oil consistency K
# (temperature) and the pad stiffness (batch) each 10 % either way, worst-case fit.
# EXPERIMENTAL: today IPOPT does not converge on this problem (it is reported as a
# failure with its diagnosis); the single-scenario profile design does converge.
name: robust
description: >
  Reference target and values; K x {0.9, 1.0, 1.1} times pad stiffness x {0.9, 1.0, 1.1},
  one shared profile h(s), worst scenario's nrmse minimized.
solver:
  transcription: profile
  profile_knots: 40
design:
  robust: worst
scenarios:
  grid:
    consistency: [0.9, 1.0, 1.1]
    pad_stiffness: [0.9, 1.0, 1.1]
