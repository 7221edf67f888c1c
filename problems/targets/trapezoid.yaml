# A trapezoidal pulse with the reference's impulse.
name: trapezoid
target: {kind: trapezoid, peak: 5.5 MN, rise_time: 1 ms, hold_time: 3 ms, fall_time: 3 ms}
