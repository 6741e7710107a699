"""Benchmark: IPOPT kinematic synthesis against the brute-force sweep on Dask (wu2017, cylinder
radius 0.3 m, height 0.2 m, top z = -0.70 m, k_min = 0.3, varying R-r, L1, L2).

Prints the IPOPT time (NLP build + solve), the sweep's CPU and wall time, both optima and the
ratios. The machine's 2 cores are shared, so the numbers are noisy.

    python benchmarks/synthesis.py [POINTS]   # sweep values per variable, default 32
    python benchmarks/synthesis.py cycle [POINTS]   # the cycle problem, default 6

The cycle benchmark varies R-r, L1, L2 and the delta gear ratio within ``CYCLE_BOUNDS`` (the
region around wu2017 and the optimum, so that a coarse grid holds feasible designs), solves the
cycle NLP with IPOPT from wu2017, then times every design of a POINTS^4 grid with the verified
TOPP on Dask, and prints the optimum, the sweep's best, the verified recomputation and the
binding limits. Module imports are warmed first in this process and in both workers.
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


#: Design space of the cycle benchmark (m, and - for the gear ratio).
CYCLE_BOUNDS = {"R-r": (0.05, 0.30), "L1": (0.20, 0.50), "L2": (0.50, 0.90), "gear": (10.0, 80.0)}


def _warm_up() -> None:
    """Import what the timed work imports lazily (toppra loads matplotlib.pyplot, ~1 s), so that
    neither side is charged for module loading."""
    import toppra.algorithm  # noqa: F401


def cycle(points: int = 6) -> None:
    import json

    from distributed import LocalCluster

    from hybrid5.studies.synthesis import _clean

    config = study.CycleStudyConfig(bounds=CYCLE_BOUNDS, points=points)
    _warm_up()
    with tempfile.TemporaryDirectory() as tmp, \
            LocalCluster(n_workers=2, threads_per_worker=1) as cluster, dask_client(
                cluster.scheduler_address) as client:
        client.run(_warm_up)
        result = study.run_cycle_study(config, Path(tmp), scheduler=cluster.scheduler_address)
    s = _clean(result["summary"])
    opt, check, sw = s["optimum"], s["check"], s["sweep"]
    print(f"IPOPT: {opt['cycle_time']:.6f} s (NLP, {s['first_solve']['iterations']} iterations, "
          f"{s['ipopt_seconds']:.2f} s) at {json.dumps(opt['values'])}")
    print(f"  verified TOPP: same grid {check['same_grid']['cycle_time']:.6f} s "
          f"({100 * check['nlp_vs_same_grid']:+.3f} %), fine grid {check['fine']['cycle_time']:.6f} s"
          f" ({100 * check['nlp_vs_fine']:+.3f} %), verified {check['fine']['verified']}")
    print(f"  binding: {opt['binding']}; {opt['active']}")
    print(f"  {s['base_design']['name']}: {s['base_design']['cycle_time']:.6f} s; optimum "
          f"{100 * s['gain_over_base']:.1f} % faster; dense recheck passed {s['recheck']['passed']}")
    print(f"sweep: {sw['n_designs']} designs, {sw['n_feasible']} feasible, best "
          f"{sw.get('best', {}).get('cycle_time')} s; optimum timed alike "
          f"{sw.get('ipopt_evaluated_like_sweep')} s; {sw['cpu_seconds']:.1f} CPU s, "
          f"{sw['wall_seconds']:.1f} s wall on 2 workers: IPOPT (2 threads) "
          f"{sw.get('speedup_wall', 0):.1f}x faster wall to wall, {sw.get('speedup_cpu', 0):.1f}x "
          "sweep CPU s per IPOPT wall s")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "cycle":
        cycle(int(sys.argv[2]) if len(sys.argv) > 2 else 6)
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 32)
