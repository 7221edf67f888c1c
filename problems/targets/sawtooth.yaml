# A terminal-peak sawtooth (MIL-STD-810 shock shape) with the reference's impulse.
name: sawtooth
target: {kind: terminal_peak_sawtooth, peak: 7.8 MN, rise_time: 6 ms, fall_time: 1 ms}
