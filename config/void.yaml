# A void (hanging sleepers, docs/THEORY.md §11): 2 m of track whose support has dropped to
# n = 0.2 of the foundation stiffness. A project example: round values, not a measured void.
# The softest part sets the critical speed (340 m/s here) and the mesh's decay length.
# Unlisted keys keep the defaults of default.yaml (the paper's sine irregularity, 90 m/s).
#   rail-mem-study run --config config/void.yaml
track:
  segments:                   # n_j = k_j/k1 from start_m on; k1 before the first
    - {start_m: 45.0, stiffness_ratio: 0.2}   # the void
    - {start_m: 47.0, stiffness_ratio: 1.0}   # sound track again after 2 m
analysis:
  window_reference: start
  window_offset: 40.0         # m; episodes counted from 5 m before the void
solver:
  distance: 90.0              # m
