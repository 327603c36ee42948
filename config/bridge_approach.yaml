# Bridge approach (docs/THEORY.md §11): soft embankment -> 10 m of stiff bridge deck (n = 8)
# -> soft embankment. A project example: round values chosen to show a soft-stiff-soft
# profile, not a measured bridge. Unlisted keys keep the defaults of default.yaml (the
# paper's sine irregularity, 90 m/s).
#   rail-mem-study run --config config/bridge_approach.yaml
track:
  segments:                   # n_j = k_j/k1 from start_m on; k1 before the first
    - {start_m: 40.0, stiffness_ratio: 8.0}   # bridge deck starts 40 m from the start of travel
    - {start_m: 50.0, stiffness_ratio: 1.0}   # back onto the embankment after 10 m
analysis:
  window_reference: start     # the shorthand's transition.position is not the profile's
  window_offset: 35.0         # m; episodes counted from 5 m before the deck
solver:
  distance: 90.0              # m; 40 m of embankment behind the deck
