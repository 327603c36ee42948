"""Benchmark of the physics core: time per Newmark step and the Table 5 grid wall time.

Each figure is printed beside a baseline measured in the same run:
(i) uniform track, Hertz, 90 m/s: the model vs. the same model solving with LAPACK
    ``dgbtrs`` (partial pivoting) instead of the unpivoted ``dtbsv`` sweeps;
(ii) transition n = 8 at 90 m/s, x0 = 45 m, run to 90 m (the Table 5 layout, all three
    phases): the model (twisted solve from fixed k1/k2 factors) vs. the same model
    re-factoring the changed band matrix with ``dgbtrf`` whenever the transition moves;
(iii) the same, timed only while x0 is inside the mesh (every step changes the matrix);
(iv) the Table 5 grid (20 runs) on 2 processes vs. 1 process.
Per-step figures are the best of three runs (the machine may be shared).

Usage: ``python3 benchmarks/bench_core.py [--quick]``. Exit code 0 on success.
"""
from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from rail_mem_sim.model import banded  # noqa: E402
from rail_mem_sim.model.params import load_config, load_grid  # noqa: E402
from rail_mem_sim.model.solver import TrackVehicleModel  # noqa: E402


class PivotedModel(TrackVehicleModel):
    """Baseline (i): every solve through dgbtrs with partial pivoting."""

    def _factor(self):
        super()._factor()
        self._lu = banded.PivotedBandSolver(self.rail.keff_band)


class RefactorModel(TrackVehicleModel):
    """Baseline (ii, iii): update the changed elements and re-factor the band every move."""

    def _configure(self):
        super()._configure()
        if self._twisted is not None:
            self._twisted = None
            self._rhs = np.zeros(self.rail.n_dof)
            self._factor()


def per_step_us(cls, overrides, warm_up, steps, repeats=3):
    """Best of ``repeats`` runs: microseconds per step over ``steps`` steps after ``warm_up``."""
    best = float("inf")
    for _ in range(repeats):
        model = cls(load_config(overrides=overrides))
        model.advance(warm_up)
        t = time.perf_counter()
        batch = model.advance(steps)
        best = min(best, (time.perf_counter() - t) / len(batch) * 1e6)
    return best


def _run_case(cfg):
    return TrackVehicleModel(cfg).advance(10**7).contact_force.max()


def grid_seconds(workers):
    cases = [cfg for _, cfg in load_grid(ROOT / "config" / "table5.yaml").cases()]
    t = time.perf_counter()
    if workers == 1:
        for cfg in cases:
            _run_case(cfg)
    else:
        with ProcessPoolExecutor(workers) as pool:
            list(pool.map(_run_case, cases))
    return time.perf_counter() - t


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps, no grid timing")
    args = parser.parse_args(argv)
    steps = 300 if args.quick else 1300
    dt = 0.0005
    uniform = {"transition.stiffness_ratio": 1.0, "irregularity.amplitude": 0.0005,
               "solver.distance": 1e4}
    table5 = {"transition.stiffness_ratio": 8.0, "irregularity.amplitude": 0.0005,
              "transition.position": 45.0, "solver.distance": 90.0}
    # x0 enters the mesh (30 m ahead of the wheel) after 1 m and leaves it after 61 m
    inside = dict(table5, **{"transition.position": 31.0, "solver.distance": 200.0})
    whole = (20, 10**7)
    cases = [
        ("uniform, Hertz, 90 m/s", uniform, (20, steps), PivotedModel, "dgbtrs solve", 50.0),
        ("transition n=8, 90 m/s", table5, whole, RefactorModel, "dgbtrf per move", 100.0),
        ("  x0 inside the mesh", inside, (30, steps), RefactorModel, "dgbtrf per move", 100.0),
    ]
    rows = [(name, per_step_us(TrackVehicleModel, cfg, *span), per_step_us(base, cfg, *span),
             base_name, target) for name, cfg, span, base, base_name, target in cases]
    print(f"{'case':26s} {'us/step':>9s} {'x real time':>11s} {'baseline':>9s} {'speed-up':>8s}  target")
    ok = True
    for name, us, base, base_name, target in rows:
        print(f"{name:26s} {us:9.1f} {dt * 1e6 / us:11.1f} {base:9.1f} {base / us:8.2f}x  "
              f"<= {target:.0f} us ({base_name} baseline)")
        ok &= us <= target
    if not args.quick:
        t2, t1 = grid_seconds(2), grid_seconds(1)
        print(f"Table 5 grid (20 runs): {t2:.2f} s on 2 processes, baseline 1 process {t1:.2f} s "
              f"({t1 / t2:.2f}x); target < 10 s")
        ok &= t2 < 10.0
    print("all targets met" if ok else "some targets missed", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
