"""Benchmark: IPOPT synthesis against brute-force sweeps on Dask (wu2017, cylinder radius 0.3 m,
height 0.2 m, top z = -0.70 m, k_min = 0.3).

Prints the IPOPT time (NLP build + solve), the sweeps' CPU and wall time, the optima and the
ratios. The machine's 2 cores are shared, so the numbers are noisy.

    python benchmarks/synthesis.py [POINTS]        # kinematic problem (R-r, L1, L2), POINTS^3 grid
    python benchmarks/synthesis.py cycle [MAX]     # cycle problem (R-r, L1, L2, gear)
    python benchmarks/synthesis.py cycle MAX box   # the same within ``BOX_BOUNDS``

The cycle benchmark solves the cycle NLP with IPOPT from wu2017 within the toolkit's default
bounds (``DEFAULT_BOUNDS``), times the optimum like a swept design (the verified TOPP on 200
gridpoints, refined), then runs regular N^4 grid sweeps, N = 2, 3, ..., each design timed by the
verified TOPP on Dask, until one comes within ``SWEEP_TOLERANCE`` (0.5 %) of the optimum: *the
sweep that finds it*, whose wall and CPU time the IPOPT time is compared with. ``box`` uses
``BOX_BOUNDS`` instead, a box drawn around the known optimum (coarse grids land near it there).
Module imports are warmed first in this process and in both workers, so that neither side is
charged for loading toppra and matplotlib.

The IPOPT side is timed three ways before the study, each wall to wall (NLP build + solve):
uncompiled (the code before the compiled NLP, ``CycleNLP(compiled=False)``: CasADi's virtual
machine, gridpoint rows on 2 threads), compiled from a cold cache (every ``cycle_nlp-*`` entry
of the cache removed first, so the C is generated and built inside the timed span) and compiled
from the warm cache; the sweep's time is compared with each.
"""

from __future__ import annotations

import math
import os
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
    best = sweep.best.objective
    print(f"IPOPT:  L1 + L2 = {optimum.objective:.6f} m in {ipopt:.3f} s "
          f"({optimum.stats.iterations} iterations)")
    print(f"sweep:  L1 + L2 = {best:.6f} m, {sweep.n_designs} designs, "
          f"{sweep.cpu_seconds:.2f} CPU s, {sweep.wall_seconds:.2f} s wall on 2 workers")
    print(f"IPOPT better by {100 * (best - optimum.objective) / best:.2f} %; "
          f"faster by {sweep.cpu_seconds / ipopt:.1f}x (CPU), "
          f"{sweep.wall_seconds / ipopt:.1f}x (wall)")


#: A box around wu2017 and the optimum (m, and - for the gear ratio): ``cycle MAX box``.
BOX_BOUNDS = {"R-r": (0.05, 0.30), "L1": (0.20, 0.50), "L2": (0.50, 0.90), "gear": (10.0, 80.0)}


def _warm_up() -> None:
    """Import what the timed work imports lazily (toppra loads matplotlib.pyplot, ~1 s)."""
    import toppra.algorithm  # noqa: F401


def _timed_solve(problem, compiled: bool) -> tuple[float, sy.CycleNLP, sy.CycleResult]:
    """Wall time (s) of building the cycle NLP and solving it, the NLP and its result."""
    start = time.perf_counter()
    nlp = sy.CycleNLP(problem, compiled=compiled)
    result = sy.solve_cycle(problem, nlp=nlp)
    return time.perf_counter() - start, nlp, result


def _ipopt_three_ways(problem) -> dict[str, float]:
    """IPOPT wall times: uncompiled, compiled from a cold cache, compiled from the warm one."""
    from hybrid5.kinematics.compiled import cache_dir

    seconds, results = {}, {}
    seconds["uncompiled"], _, results["uncompiled"] = _timed_solve(problem, False)
    for entry in cache_dir().glob("cycle_nlp-*"):
        entry.unlink()
    for name in ("cold", "warm"):
        seconds[name], nlp, results[name] = _timed_solve(problem, True)
    ref = results["uncompiled"]
    for name in ("cold", "warm"):
        res = results[name]
        print(f"IPOPT {name + ' cache':<10}: {seconds[name]:6.2f} s (build {res.stats.times['build']:.2f} "
              f"s), {res.cycle_time:.9f} s, relative to uncompiled "
              f"{res.cycle_time / ref.cycle_time - 1.0:+.1e}, {res.stats.iterations} iterations")
    print(f"IPOPT uncompiled: {seconds['uncompiled']:6.2f} s, {ref.cycle_time:.9f} s, "
          f"{ref.stats.iterations} iterations; library {nlp.library}")
    return seconds


def cycle(max_points: int = 10, box: bool = False) -> None:
    from distributed import LocalCluster

    config = study.CycleStudyConfig(bounds=BOX_BOUNDS if box else {}, points=0)
    problem = config.problem()
    _warm_up()
    ipopt_seconds = _ipopt_three_ways(problem)
    with tempfile.TemporaryDirectory() as tmp, \
            LocalCluster(n_workers=2, threads_per_worker=1) as cluster, dask_client(
                cluster.scheduler_address) as client:
        client.run(_warm_up)
        result = study.run_cycle_study(config, Path(tmp))
        opt, check, ipopt = result.optimum, result.check, result.ipopt_seconds
        print(f"bounds: {problem.bounds}")
        print(f"IPOPT: {opt.cycle_time:.6f} s (NLP, {result.first_solve.iterations} iterations, "
              f"{ipopt:.2f} s build + solve in the study, warm cache) at "
              f"{ {k: round(v, 5) for k, v in opt.values.items()} }")
        print(f"  verified TOPP: same grid {check.same_grid.cycle_time:.6f} s "
              f"({100 * check.nlp_vs_same_grid:+.3f} %), fine grid "
              f"{check.fine.cycle_time:.6f} s ({100 * check.nlp_vs_fine:+.3f} %), "
              f"verified {check.fine.verified}")
        print(f"  binding: {dict(opt.binding)}; {list(opt.active)}")
        print(f"  {result.base_design.name}: {result.base_design.cycle_time:.6f} s; optimum "
              f"{100 * result.gain_over_base:.1f} % faster; dense recheck passed "
              f"{result.recheck.passed}")
        ours = sy.evaluate_cycle(problem, {n: opt.values[n] for n in problem.vary},
                                 n_gridpoints=study.CYCLE_SWEEP_GRIDPOINTS).cycle_time
        print(f"  timed like a swept design: {ours:.6f} s")
        print("   N  designs  feasible  best (s)   vs IPOPT   wall (s)  CPU (s)")
        found = None
        for n in range(2, max_points + 1):
            sw = study.run_cycle_sweep(problem, n, Path(tmp) / f"sweep-{n}", client)
            best = None if sw.best is None else sw.best.cycle_time
            gap = math.inf if best is None else best / ours - 1.0
            shown = "no feasible design  " if best is None else f"{best:.6f}  {100 * gap:+7.3f} %"
            print(f"  {n:2d} {sw.n_designs:8d} {sw.n_feasible:9d}  {shown}  "
                  f"{sw.wall_seconds:8.1f} {sw.cpu_seconds:8.1f}", flush=True)
            if gap <= study.SWEEP_TOLERANCE:
                found = sw
                break
    if found is None:
        print(f"no grid up to {max_points}^{len(problem.vary)} comes within "
              f"{100 * study.SWEEP_TOLERANCE} % of the optimum")
        return
    for name, ipopt in (("warm cache", ipopt_seconds["warm"]), ("cold cache", ipopt_seconds["cold"]),
                        ("uncompiled", ipopt_seconds["uncompiled"])):
        print(f"the sweep that finds it ({found.points}^{len(problem.vary)} designs) against "
              f"IPOPT, {name}: {found.wall_seconds / ipopt:.1f}x faster wall to wall, "
              f"{found.cpu_seconds / ipopt:.1f}x sweep CPU s per IPOPT wall s")
    print(f"(a shared machine: load average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "cycle":
        cycle(int(sys.argv[2]) if len(sys.argv) > 2 else 10, box="box" in sys.argv[3:])
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 32)
