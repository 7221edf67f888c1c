# The reference target and values, one part designed for the share of a test hall's
# scatter that meets the acceptance (design.robust: yield): the nominal values and 24
# seeded samples of the tolerances: block below (problems/tolerance.yaml's scatter and
# criteria), a smooth share as the objective (docs/problem-files.md, design.robust).
# Measure its part's yield on 2000 samples:
#   shockopt tolerance problems/tolerance.yaml --profile results/yield/design/profile.csv
name: yield
description: >
  Reference target and values; one part for the largest share of tolerance.yaml's
  scatter (oil, pad, shot and machining) within nrmse 6 %, peak 10 %, time to peak 0.2 ms.
model:
  oil_temperature: 40 degC
solver:
  transcription: profile
  profile_knots: 40
design:
  robust: yield
  yield_samples: 24
tolerances:
  samples: 2000
  seed: 1
  inputs:
    oil_temperature: {distribution: normal, std: 1 K}
    consistency: {distribution: normal, rel_std: 2 %}
    flow_index: {distribution: normal, std: 0.002}
    pad_stiffness: {distribution: uniform, rel_half_width: 10 %}
    pad_damping: {distribution: uniform, rel_half_width: 20 %}
    impact_velocity: {distribution: normal, std: 0.1 m/s}
    moving_mass: {distribution: normal, std: 2 kg}
    gap_offset: {distribution: normal, std: 5 um}
    gap_waviness: {distribution: normal, std: 2 um, wavelength: 20 mm}
  acceptance:
    nrmse: 6 %
    peak_error: 10 %
    time_to_peak_error: 0.2 ms
