# The reference of random_track_jumps.yaml (docs/RESULTS.md): the same 240 cases on a
# uniform track (n = 1), episodes counted over the same window (from 40 m), so that the
# share of jumps the transition adds can be read off.
#   rail-mem-study sweep config/sweeps/random_track_jumps_uniform.yaml --out results/random_jumps_uniform
#   rail-mem-study sweep-report results/random_jumps_uniform            # Markdown on stdout
#   rail-mem-study sweep-report results/random_jumps_uniform --out docs/random_track_jumps_uniform.png
#   rail-mem-study sweep-report results/random_jumps_uniform --field daf   # mean DAF
base:
  irregularity.kind: spectrum
  irregularity.min_wavelength: 1.0
  irregularity.max_wavelength: 50.0
  transition.stiffness_ratio: 1.0
  transition.position: 45.0
  solver.distance: 90.0
axes:
  irregularity.spectrum: [fra4, fra5, fra6]
  vehicle.speed: [30.0, 50.0, 70.0, 90.0]
  irregularity.seed: {seeds: 20}                  # the integers 0 ... 19
report: {field: jump_probability, x: irregularity.spectrum, y: vehicle.speed}
