"""The fine step where it is needed (issue 20): a 90 m run with a wheel flat against the same run
without it and against the run at the fine step throughout, in the same process; prints the
time of each (the model built and run), the records at each step (solver.dt, medium, fine),
the peak force of the run and of each impact, and their differences.

    python benchmarks/bench_defects.py [--speeds 30 60 90] [--flat 0.05] [--support continuous]
                                       [--mesh 0] [--repeats 5]

Goal (issue 20): the refined run costs at most 2x the run without a flat and gives the peak
force of the uniformly fine run within 1 %. Exits 1 if a speed misses either.
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from rail_mem_sim.model import defects
from rail_mem_sim.model.params import validate
from rail_mem_sim.model.solver import TrackVehicleModel


def run(cfg, repeats: int):
    """(median wall time of building the model and running it (s), the last batch)."""
    times, batch = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        model = TrackVehicleModel(cfg)
        batch = model.advance(math.ceil(cfg['solver.distance'] / (cfg['vehicle.speed'] * cfg['solver.dt'])) + 10)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), batch


def impact_peaks(cfg, batch) -> np.ndarray:
    """The largest force of each wheel turn after the flat's first passage (N)."""
    circumference = 2.0 * math.pi * cfg['contact.wheel_radius']
    turn = np.floor((batch.position - cfg['wheel.flat_position']) / circumference)
    return np.array([batch.contact_force[turn == k].max() for k in range(int(turn.max()))])


def step_counts(cfg, batch, m1: int, m: int) -> str:
    """How many records were taken at solver.dt, at the medium and at the fine step."""
    dt = np.diff(batch.time, prepend=0.0)
    counts = [int(np.isclose(dt, cfg['solver.dt'] / k, rtol=1e-6).sum()) for k in (1, m1, m)]
    return f'{counts[0]} + {counts[1]} medium + {counts[2]} fine'


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--speeds', type=float, nargs='+', default=[30.0, 60.0, 90.0])
    ap.add_argument('--flat', type=float, default=0.05, help='flat length (m)')
    ap.add_argument('--support', choices=('continuous', 'sleepers'), default='continuous')
    ap.add_argument('--mesh', type=float, default=0.0, help='mesh.length (m), 0 automatic')
    ap.add_argument('--repeats', type=int, default=5)
    args = ap.parse_args()
    common = {'irregularity.amplitude': 0.0, 'mesh.length': args.mesh, 'solver.distance': 90.0,
              'track.support': args.support}
    warm = validate({**common, 'wheel.flat_length': args.flat, 'solver.distance': 5.0})
    TrackVehicleModel(warm).advance(10**6)                  # compile outside the timing
    print(f'flat {args.flat * 1e3:g} mm, 90 m, {args.support} track, mesh {args.mesh or "automatic"}, '
          f'median of {args.repeats}; the fine step held {defects.fine_after(warm, 1) * 1e3:g} ms '
          f'after the flat and the last loss of contact')
    missed = False
    for speed in args.speeds:
        base = validate({**common, 'vehicle.speed': speed})
        flat = validate({**base, 'wheel.flat_length': args.flat})
        m1, m2 = defects.levels(flat, speed)
        fine = validate({**flat, 'solver.dt': base['solver.dt'] / (m1 * m2), 'solver.defect_steps': 10})
        t_base, b_base = run(base, args.repeats)
        t_flat, b_flat = run(flat, args.repeats)
        t_fine, b_fine = run(fine, 1)
        p_flat, p_fine = impact_peaks(flat, b_flat), impact_peaks(fine, b_fine)
        worst = np.abs(p_flat / p_fine - 1.0).max()
        cost = t_flat / t_base
        missed |= cost > 2.0 or worst > 0.01
        print(f'{speed:5.0f} m/s  steps {base["solver.dt"] * 1e6:g}/{base["solver.dt"] / m1 * 1e6:g}/'
              f'{base["solver.dt"] / (m1 * m2) * 1e6:g} us: no flat {t_base * 1e3:.1f} ms '
              f'({len(b_base)} steps), flat {t_flat * 1e3:.1f} ms ({step_counts(flat, b_flat, m1, m1 * m2)}, '
              f'x{cost:.2f}), fine throughout {t_fine * 1e3:.0f} ms ({len(b_fine)}); peak '
              f'{p_flat.max() / 1e3:.2f} kN vs {p_fine.max() / 1e3:.2f} kN '
              f'({p_flat.max() / p_fine.max() - 1.0:+.2%}), first impact {p_flat[0] / p_fine[0] - 1.0:+.2%}, '
              f'worst of {len(p_flat)} impacts {worst:.2%}', flush=True)
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(main())
