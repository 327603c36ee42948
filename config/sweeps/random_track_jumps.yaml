# Jump study on random track (issue 11, docs/RESULTS.md): the share of 20 random realisations
# (seeds) of an FRA class in which the wheel loses contact, by class and speed, at a
# transition of n = 8 at x0 = 45 m (episodes counted from x0 - 5 m). 3 x 4 x 20 = 240 cases;
# the spectrum replaces the sine (irregularity.kind = spectrum), band 1-50 m, ramped in over
# the first 3 m as the sine is. random_track_jumps_uniform.yaml: the same on n = 1.
#   rail-mem-study sweep config/sweeps/random_track_jumps.yaml --out results/random_jumps
#   rail-mem-study sweep-report results/random_jumps                  # Markdown on stdout
#   rail-mem-study sweep-report results/random_jumps --out docs/random_track_jumps.png
#   rail-mem-study sweep-report results/random_jumps --field daf      # mean DAF over seeds
base:
  irregularity.kind: spectrum
  irregularity.min_wavelength: 1.0
  irregularity.max_wavelength: 50.0
  transition.stiffness_ratio: 8.0
  transition.position: 45.0
  solver.distance: 90.0
axes:
  irregularity.spectrum: [fra4, fra5, fra6]
  vehicle.speed: [30.0, 50.0, 70.0, 90.0]
  irregularity.seed: {seeds: 20}                  # the integers 0 ... 19
report: {field: jump_probability, x: irregularity.spectrum, y: vehicle.speed}
