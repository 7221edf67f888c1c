# written by benchmarks/example_shots.py: synthetic shots of a machine unlike the
# textbook (see TRUE there), 1 % noise
problem: ../../../problems/machine.yaml
fit: [consistency, flow_index, pad_stiffness, pad_damping, kinetic_loss, bulk_modulus]
shots:
  - {file: shot1.csv, impact_velocity: 12 m/s, part: ../../reference/design/profile.csv}
  - {file: shot2.csv, impact_velocity: 15 m/s, part: ../../reference/design/profile.csv}
  - {file: shot3.csv, impact_velocity: 14 m/s, part: ../../machine/design/profile.csv}
