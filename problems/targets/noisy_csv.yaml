# The reference curve as a noisy measurement (generate_csv.py): 1 % of peak noise.
name: noisy_csv
target: {kind: csv, file: noisy_breech.csv}
