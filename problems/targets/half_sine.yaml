# A half-sine pulse with the reference's impulse (27.5 kN s, which the impact momentum
# sets); the reference values otherwise.  One of the target kinds of
# benchmarks/bench_targets.py and tests/test_strategy.py.
name: half_sine
target: {kind: half_sine, peak: 5.4 MN, duration: 8 ms}
