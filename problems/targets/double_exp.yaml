# A double-exponential pulse as a table (generate_csv.py), the reference's impulse.
name: double_exp
target: {kind: csv, file: double_exp.csv}
