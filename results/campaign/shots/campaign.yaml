problem: ../../../problems/tolerance.yaml
part: ../../reference/design/profile.csv
fit:
- consistency
- pad_stiffness
- pad_damping
filter: CFC1000
pad_batches:
  B3:
    pad_stiffness: 4.9e+08 N/m
shots:
- file: shot1.csv
  impact_velocity: 14.4026 m/s
  oil_temperature: 309.15 K
  pad_batch: B1
- file: shot2.csv
  impact_velocity: 13.5478 m/s
  oil_temperature: 309.311 K
  pad_batch: B1
- file: shot3.csv
  impact_velocity: 13.7836 m/s
  oil_temperature: 310.307 K
  pad_batch: B1
- file: shot4.csv
  impact_velocity: 14.6259 m/s
  oil_temperature: 313.143 K
  pad_batch: B1
- file: shot5.csv
  impact_velocity: 14.4413 m/s
  oil_temperature: 311.158 K
  pad_batch: B2
- file: shot6.csv
  impact_velocity: 15.1398 m/s
  oil_temperature: 313.681 K
  pad_batch: B2
next:
  oil_temperature: 313.808 K
  pad_batch: B2
  impact_velocity:
    min: 10.0 m/s
    max: 20.0 m/s
seed: 0
