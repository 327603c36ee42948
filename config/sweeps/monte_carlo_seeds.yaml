# Monte Carlo: the jump probability (share of random track realisations with loss of contact)
# over stiffness ratio and track class, 20 seeds per point (4 x 3 x 20 = 240 cases). The
# railhead is a random realisation of the spectrum (irregularity.kind: spectrum); the seed
# selects the realisation. Every key of the schema may be an axis or a base value.
#   rail-mem-study sweep config/sweeps/monte_carlo_seeds.yaml --out results/mc
#   rail-mem-study sweep-report results/mc --field jump_probability --out results/mc/map.png
base: {vehicle.speed: 90.0, solver.distance: 90.0, irregularity.kind: spectrum}
axes:
  transition.stiffness_ratio: [1, 2, 4, 8]
  irregularity.spectrum: [fra4, fra5, fra6]
  irregularity.seed: {seeds: 20}                  # the integers 0 ... 19
report: {field: jump_probability, x: transition.stiffness_ratio, y: irregularity.spectrum}
