# The reference problem (every model value at its default) with the scatter of a test
# hall: `shockopt tolerance problems/tolerance.yaml --profile results/reference/design/profile.csv`
name: reference
description: the reference part under oil, pad, shot and machining scatter (assumed spreads)
model:
  oil_temperature: 40 degC       # the design's; K = 0.55 Pa s^n holds there (model.oil: VG 46)
tolerances:
  samples: 2000
  seed: 1
  inputs:
    oil_temperature: {distribution: normal, std: 1 K}          # K changes about 4 %/K
    consistency: {distribution: normal, rel_std: 2 %}          # oil batch to batch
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
  # the stand operator's chart: the impact velocity that restores the target when the
  # oil is colder or warmer than the design's 40 degC (model.oil: an ISO VG 46 oil)
  operating_chart:
    oil_temperatures: [30 degC, 35 degC, 38 degC, 40 degC, 42 degC, 45 degC, 50 degC]
    impact_velocity: {min: 10 m/s, max: 20 m/s}
