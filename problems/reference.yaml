# The reference problem of ../shared/design/model.md: the paper's values and
# the documented assumptions.  Every value below is also shockopt's default;
# a test checks that this file resolves to the built-in reference problem.
name: reference
description: >
  Paper values (V0 15 m/s, shock mass 6900 kg, K 0.55 Pa s^0.9, n 0.9, L 100 mm,
  436 mm bore) with the assumed split, pad and recoil mass; breech-force target.
model:
  impact_velocity: 15 m/s           # paper 5.1
  recoil_mass: 2500 kg              # assumption
  moving_mass: 500 kg               # assumption (shock mass 6900 kg, paper 5.5)
  fixed_mass: 6400 kg               # assumption
  pad_stiffness: 5e8 N/m            # assumption
  pad_damping: 2e4 N*s/m            # assumption
  consistency: 0.55 Pa*s^0.9        # K, the paper's "kinetic viscosity" eta
  flow_index: 0.9                   # paper 5.5
  land_length: 100 mm               # paper 5.5
  cylinder_radius: 218 mm           # 436 mm bore, paper 2.2
  rod_radius: 155 mm                # 310 mm moving block, assumption
  gap_radius: 155 mm                # assumption
  damping_law: paper                # eq. (45) as printed
  recuperator_force: 50000 N        # eq. (5)
  recuperator_length: 2.15 m        # eq. (5)
  recuperator_exponent: 1.3         # eq. (5)
  brake_coefficient: 1580 N*s/m     # eq. (8)
  friction: 10500 N                 # eq. (9), firing angle 0
  recoil_length: 1 m                # admissible recoil travel, assumption
  speed_smoothing: 1e-3 m/s         # smooth V^n below this closing speed
target:                             # model.md: the live-fire curve of Fig. 12 is not data
  kind: breech
  peak: 9.5 MN
  rise_time: 1.5 ms
  decay_time: 2.2 ms
  duration: 10 ms
design:
  gap_min: 0.2 mm
  gap_max: 12 mm
  gap_rate_limit: 5 m/s             # |dh/dt| = 5 mm/ms
  stroke_limit: 100 mm              # 120 mm fixed block, 80 mm moving block (assumed limit)
  pressure_limit: 250 MPa           # assumption
  limit_tolerance: 1e-3             # a verified limit may be exceeded by 0.1 % of it
  objective: muzzle_force
  regularization: 1e-6
solver:
  scheme: radau
  degree: 3
  intervals: 100
simulation:
  # the verified event ends after the target's duration once the muzzle force is
  # below unload_fraction of the target's peak with the blocks no longer closing
  end_speed: 0.1 m/s
  unload_fraction: 0.01
  pulse_threshold: 0.1              # pulse duration: force >= 10 % of its peak
