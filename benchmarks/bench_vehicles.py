"""Benchmark of whole vehicles: time per Newmark step for 1, 4 and 12 wheels, beside a baseline.

Cases (Hertz, 0.1 m elements, the automatic mesh: 60 m for one wheel, 80 m for a half car,
130 m for a 3-car train; dt = 0.5 ms, so real time is 500 us/step), each uniform (0.5 mm sine)
and with a transition of n = 8 timed while x0 is inside the mesh, and a bridge approach
(``track.segments``: soft -> 10 m of n = 8 -> soft, both change points in the mesh while
timed): 1 wheel (the paper's sprung mass), a half car (4 wheels), a 3-car train (12 wheels).

Baseline, in the same run: the one-wheel step as it was before the multi-wheel kernel (commit
``BASE_COMMIT``, extracted with ``git archive`` into a temporary directory and imported as
``base_model``), for the one-wheel cases. Figures: best of three, wall clock and, in brackets,
CPU time of this process (the machine is shared).

Goals (issue 10): single wheel on a transition <= 25 us, half car on a transition >= 5x real
time (<= 100 us), 3-car train >= 1x (<= 500 us); the bridge approach as fast as the single
transition (issue 11; within 10 %).

Usage: ``python3 benchmarks/bench_vehicles.py [--quick]``. Exit code 0 when every goal is met.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'benchmarks'))

from bench_core import DT_US, _us, import_old_model, per_step_us  # noqa: E402

from rail_mem_sim.model.params import load_config  # noqa: E402
from rail_mem_sim.model.solver import TrackVehicleModel  # noqa: E402

#: The last commit of the one-wheel kernel and solver.
BASE_COMMIT = '9fe790e'
ROUGH = {'irregularity.amplitude': 0.0005, 'solver.distance': 400.0}
VEHICLES = {'1 wheel': {}, 'half car (4 wheels)': {'vehicle.model': 'half_car'},
            '3-car train (12 wheels)': {'vehicle.model': 'half_car', 'train.cars': 3}}


def tracks(front: float) -> dict[str, dict]:
    """Uniform, a transition and a bridge approach whose change points enter the mesh (its
    front ``front`` m ahead of the leading wheel) 1 m after the start; timing starts after 30
    steps (1.35 m) and lasts at most 1300 steps (58.5 m), so they stay inside."""
    x0 = front + 1.0
    return {'uniform': {'transition.stiffness_ratio': 1.0},
            'transition n=8': {'transition.stiffness_ratio': 8.0, 'transition.position': x0},
            'bridge 10 m n=8': {'track.segments': [{'start_m': x0, 'stiffness_ratio': 8.0},
                                                   {'start_m': x0 + 10.0, 'stiffness_ratio': 1.0}]}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='fewer steps')
    args = parser.parse_args(argv)
    span = (30, 300 if args.quick else 1300, None)
    goals = {('1 wheel', 'transition n=8'): 25.0, ('half car (4 wheels)', 'transition n=8'): 100.0,
             ('3-car train (12 wheels)', 'transition n=8'): 500.0}
    results, ok = {}, True
    print(f"{'case':46s} {'us/step (cpu)':>14s} {'x real':>6s} {'base us (cpu)':>14s} "
          f"{'x real':>6s}  goal")
    with tempfile.TemporaryDirectory() as workdir:
        base_model, base_config = import_old_model(Path(workdir), BASE_COMMIT, 'base_model')
        for vehicle, overrides in VEHICLES.items():
            front = TrackVehicleModel(load_config(overrides=overrides)).rail.nodes[-1]
            for track, layout in tracks(front).items():
                cfg = {**ROUGH, **overrides, **layout}
                new = per_step_us(lambda: TrackVehicleModel(load_config(overrides=cfg)), *span)
                results[vehicle, track] = new
                base = '-'
                if vehicle == '1 wheel' and 'track.segments' not in cfg:
                    old = per_step_us(lambda: base_model(base_config(overrides=cfg)), *span)
                    base = f'{_us(old)} {DT_US / old[0]:6.1f}'
                goal = goals.get((vehicle, track))
                met = goal is None or new[0] <= goal
                ok &= met
                print(f"{vehicle + ', ' + track:46s} {_us(new)} {DT_US / new[0]:6.1f} "
                      f"{base:>21s}  {'' if goal is None else f'<= {goal:.0f} us'}"
                      f"{'' if met else '  MISSED'}")
    for vehicle in VEHICLES:
        ratio = results[vehicle, 'bridge 10 m n=8'][1] / results[vehicle, 'transition n=8'][1]
        print(f'bridge / single transition, {vehicle}: {ratio:.2f} (CPU time)')
        ok &= ratio <= 1.1
    print('all goals met' if ok else 'some goals missed', file=sys.stderr)
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
