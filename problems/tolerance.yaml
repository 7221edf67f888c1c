# The reference problem (every model value at its default) with the scatter of a test
# hall: `shockopt tolerance problems/tolerance.yaml --profile results/reference/design/profile.csv`
name: reference
description: the reference part under oil, pad, shot and machining scatter (assumed spreads)
tolerances:
  samples: 2000
  seed: 1
  inputs:
    consistency: {distribution: normal, rel_std: 5 %}          # oil batch and a few degrees
    # n at fixed K: an oil's (K, n) fit is correlated, so this alone overstates; even
    # 0.002 is felt (the damping force goes as V^n with V ~ 15 m/s)
    flow_index: {distribution: normal, std: 0.002}
    pad_stiffness: {distribution: uniform, rel_half_width: 10 %}  # pad batches
    pad_damping: {distribution: uniform, rel_half_width: 20 %}
    impact_velocity: {distribution: normal, std: 0.1 m/s}      # shot to shot
    moving_mass: {distribution: normal, std: 2 kg}
    gap_offset: {distribution: normal, std: 5 um}              # machining, whole shaft
    gap_waviness: {distribution: normal, std: 2 um, wavelength: 20 mm}
  acceptance:
    nrmse: 6 %
    peak_error: 10 %
    time_to_peak_error: 0.2 ms
