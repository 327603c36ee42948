# Peak impact force of a fresh wheel flat (depth L^2/8R) against speed, for flats of 30, 50 and
# 80 mm (3 x 20 = 60 cases; docs/THEORY.md §16, docs/RESULTS.md). One impact: the flat first
# meets the rail at 1 m and the run ends before the wheel has turned again (2 pi R = 2.89 m).
# The report shows the row's impact_peak_force_N (the first impact of the flat's wheel; its
# impact_contact_lost says whether the wheel jumped), one curve per flat length with --lines.
#   rail-mem-study sweep config/sweeps/flat_impact_speed.yaml --out results/flat_impact
#   rail-mem-study sweep-report results/flat_impact --lines --out flat_impact.png
#   rail-mem-study sweep-report results/flat_impact --field impact_contact_lost
# On the ballasted track: --set track.support=sleepers --set sleeper.first_position=0.3.
base:
  irregularity.amplitude: 0.0
  wheel.flat_position: 1.0
  solver.distance: 3.5
  analysis.window_reference: start
  analysis.window_offset: 0.0
  analysis.sustained_window: 0.0
mode: grid
axes:
  wheel.flat_length: [0.03, 0.05, 0.08]                # m
  vehicle.speed: {start: 5.0, stop: 100.0, num: 20}    # m/s, both ends included
report: {field: impact_peak_force_N, x: vehicle.speed, y: wheel.flat_length}
