# A dipped rail joint: a vee 1 mm deep over 0.4 m (total dip angle 2 alpha = 4 D / L_d =
# 10 mrad) at 10 m, against speed (20 cases; docs/THEORY.md §16, docs/RESULTS.md). The rows
# carry the leading wheel's P1 and P2 (p1_N, p2_N, by the rules of THEORY §16); the run goes
# on 2.6 m past the dip, so P2's window (20 ms after P1) is whole up to 100 m/s. The report
# shows P2, beside the Jenkins formula with the track equivalents of docs/RESULTS.md:
#   rail-mem-study sweep config/sweeps/vee_joint_speed.yaml --out results/vee_joint
#   rail-mem-study sweep-report results/vee_joint --jenkins 2.5e7,154,1.85e4 --out vee_joint.png
# On the ballasted track: --set track.support=sleepers --set sleeper.first_position=0.3 and
# --jenkins 7.99e7,759,8.55e4.
base:
  irregularity.kind: none
  irregularity.dip_shape: vee
  irregularity.dip_depth: 1.0e-3
  irregularity.dip_length: 0.4
  irregularity.dip_position: 10.0
  solver.distance: 13.0
  analysis.window_reference: start
  analysis.window_offset: 0.0
  analysis.sustained_window: 0.0
axes:
  vehicle.speed: {start: 5.0, stop: 100.0, num: 20}    # m/s, both ends included
report: {field: p2_N, x: vehicle.speed}
