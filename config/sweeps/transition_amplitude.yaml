# The issue's example: the stiffness transition of Table 5 at 90 m/s, four stiffness ratios
# crossed with two irregularity amplitudes (8 cases, a few seconds each on one core).
#   rail-mem-study sweep config/sweeps/transition_amplitude.yaml --out results/transition
#   rail-mem-study sweep-report results/transition --out results/transition/daf.png
base: {vehicle.speed: 90.0, solver.distance: 90.0}
axes:
  transition.stiffness_ratio: [1, 2, 4, 8]
  irregularity.amplitude: [1.0e-4, 3.0e-4]
report: {field: daf, x: transition.stiffness_ratio, y: irregularity.amplitude}
