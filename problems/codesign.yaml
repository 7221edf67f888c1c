# Co-design on the reference target: the gap schedule h(t) together with the
# pad stiffness, the pad damping and the split of the 6900 kg shock mass
# between the moving and the fixed block (the total stays fixed).
# All other values are the reference problem's (the defaults).
name: codesign
description: >
  Reference target; h(t), pad stiffness and damping and the moving/fixed mass
  split optimized together.
target:
  kind: breech
  peak: 9.5 MN
  rise_time: 1.5 ms
  decay_time: 2.2 ms
  duration: 10 ms
design:
  free:
    pad_stiffness: {min: 1e8 N/m, max: 3e9 N/m}
    pad_damping: {min: 0 N*s/m, max: 3e5 N*s/m}
    moving_mass: {min: 100 kg, max: 3000 kg}
