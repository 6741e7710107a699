"""Benchmark: IPOPT kinematic synthesis against the brute-force sweep on Dask (wu2017, cylinder
radius 0.3 m, height 0.2 m, top z = -0.70 m, k_min = 0.3, varying R-r, L1, L2).

Prints the IPOPT time (NLP build + solve), the sweep's CPU and wall time, both optima and the
ratios. The machine's 2 cores are shared, so the numbers are noisy.

    python benchmarks/synthesis.py [POINTS]   # sweep values per variable, default 32
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from hybrid5.optim import synthesis as sy
from hybrid5.studies import synthesis as study
from hybrid5.studies.sweep import dask_client


def main(points: int = 32) -> None:
    problem = study.StudyConfig(points=points).problem()
    start = time.perf_counter()
    optimum = sy.solve_kinematic(problem)
    ipopt = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp, dask_client(n_workers=2) as client:
        sweep = study.run_sweep(problem, points, Path(tmp) / "chunks", client)
    best = sweep["best"]["objective"]
    print(f"IPOPT:  L1 + L2 = {optimum.objective:.6f} m in {ipopt:.3f} s "
          f"({optimum.stats.iterations} iterations)")
    print(f"sweep:  L1 + L2 = {best:.6f} m, {sweep['n_designs']} designs, "
          f"{sweep['cpu_seconds']:.2f} CPU s, {sweep['wall_seconds']:.2f} s wall on 2 workers")
    print(f"IPOPT better by {100 * (best - optimum.objective) / best:.2f} %; "
          f"faster by {sweep['cpu_seconds'] / ipopt:.1f}x (CPU), "
          f"{sweep['wall_seconds'] / ipopt:.1f}x (wall)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 32)
