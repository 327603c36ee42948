# Ramped transition (docs/THEORY.md §11): the stiffness rises to n = 8 in five steps of 2 m
# instead of one jump, as a transition zone of graded sub-base does. A project example: the
# steps are round values, not a design from a standard. Unlisted keys keep the defaults of
# default.yaml (the paper's sine irregularity, 90 m/s).
#   rail-mem-study run --config config/ramped_transition.yaml
track:
  segments:                   # n_j = k_j/k1 from start_m on; k1 before the first
    - {start_m: 40.0, stiffness_ratio: 1.5}
    - {start_m: 42.0, stiffness_ratio: 2.5}
    - {start_m: 44.0, stiffness_ratio: 4.0}
    - {start_m: 46.0, stiffness_ratio: 6.0}
    - {start_m: 48.0, stiffness_ratio: 8.0}   # the stiff track from here on
analysis:
  window_reference: start     # the shorthand's transition.position is not the profile's
  window_offset: 35.0         # m; episodes counted from 5 m before the ramp
solver:
  distance: 90.0              # m
