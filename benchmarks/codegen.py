"""Benchmark: the generated C (``hybrid5 codegen``) per call, beside the toolkit's numpy figures.

Writes the C of wu2017 to a temporary folder, builds ``libhybrid5.so`` with its Makefile
(``cc -O2 -shared -fPIC``), and a small C driver that calls ``ik``, ``fk``, ``jacobian``,
``inverse_dynamics``, ``mass_matrix`` and ``gravity`` on N seeded reachable states (several
passes; wall and CPU time from ``clock_gettime``). The driver's outputs are compared with the
toolkit (numpy kinematics, the interpreted CasADi dynamics) to 1e-12. Baselines in the same run:
``Robot.ik`` / ``Dynamics.inverse_dynamics`` called with one state (the per-call figure of the
Python API) and per state of a batch of N.

Run: ``python benchmarks/codegen.py [--n 10000] [--passes 20]``; targets ik <= 1 us and
inverse_dynamics <= 5 us per call.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from timing import best_of

from hybrid5.kinematics import Design, Robot, codegen
from hybrid5.kinematics.dynamics import Dynamics
from kinematics import reachable_sample

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "hybrid5.h"

static double now(clockid_t clock) {
  struct timespec ts; clock_gettime(clock, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char** argv) {
  long n = atol(argv[1]), passes = atol(argv[2]);
  double* in = malloc(sizeof(double) * 20 * n);   /* X, q, qd, qdd rows */
  double* out = malloc(sizeof(double) * 70 * n);  /* q, X, J, tau, M, g rows */
  int* status = malloc(sizeof(int) * n);
  FILE* f = fopen(argv[3], "rb");
  if (fread(in, sizeof(double), 20 * n, f) != (size_t)(20 * n)) return 1;
  fclose(f);
  const char* names[6] = {"ik", "fk", "jacobian", "inverse_dynamics", "mass_matrix", "gravity"};
  const long width[6] = {5, 5, 25, 5, 25, 5}, offset[6] = {0, 5, 10, 35, 40, 65};
  for (int fn = 0; fn < 6; ++fn) {
    double best_wall = 1e30, best_cpu = 1e30;
    for (long pass = 0; pass < passes; ++pass) {
      double w0 = now(CLOCK_MONOTONIC), c0 = now(CLOCK_PROCESS_CPUTIME_ID);
      for (long i = 0; i < n; ++i) {
        const double *X = in + 20 * i, *q = X + 5, *qd = X + 10, *qdd = X + 15;
        double* o = out + 70 * i + offset[fn];
        switch (fn) {
          case 0: status[i] = ik(X, o); break;
          case 1: fk(q, o); break;
          case 2: jacobian(q, o); break;
          case 3: inverse_dynamics(q, qd, qdd, o); break;
          case 4: mass_matrix(q, o); break;
          default: gravity(q, o);
        }
      }
      double wall = now(CLOCK_MONOTONIC) - w0, cpu = now(CLOCK_PROCESS_CPUTIME_ID) - c0;
      if (wall < best_wall) best_wall = wall;
      if (cpu < best_cpu) best_cpu = cpu;
    }
    printf("%s %.6e %.6e %ld\n", names[fn], best_wall / n, best_cpu / n, width[fn]);
  }
  f = fopen(argv[4], "wb");
  fwrite(out, sizeof(double), 70 * n, f);
  fwrite(status, sizeof(int), n, f);
  fclose(f);
  return 0;
}
"""


def build(folder: Path, design: Design) -> Path:
    """Generated C, its library (Makefile) and the driver, in ``folder``; the driver's path."""
    out = folder / "c"
    codegen.export(design, out)
    subprocess.run(["make", "-C", str(out)] if shutil.which("make") else
                   ["cc", "-O2", "-shared", "-fPIC", "-o", str(out / "libhybrid5.so"),
                    str(out / "hybrid5.c"), "-lm"], check=True, capture_output=True)
    (out / "driver.c").write_text(DRIVER)
    driver = out / "driver"
    subprocess.run(["cc", "-O2", "-o", str(driver), str(out / "driver.c"), f"-I{out}",
                    f"-L{out}", "-lhybrid5", f"-Wl,-rpath,{out}", "-lm"], check=True,
                   capture_output=True)
    return driver


def per_call(fn, states: int, repeat: int = 3) -> float:
    """Best wall time (s) of ``fn()`` divided by the ``states`` it evaluates."""
    return best_of(fn, repeat)[0] / states


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="states (default 10^4)")
    parser.add_argument("--passes", type=int, default=20, help="driver passes (best kept)")
    parser.add_argument("--single", type=int, default=300, help="states for the one-by-one calls")
    args = parser.parse_args(argv)
    if shutil.which("cc") is None:
        print("no C compiler 'cc' on PATH: nothing to benchmark")
        return {}

    design = Design.load("wu2017")
    robot = Robot(design)
    q, poses = reachable_sample(robot, args.n, seed=1)
    rng = np.random.default_rng(2)
    qd, qdd = rng.normal(0.0, 2.0, q.shape), rng.normal(0.0, 20.0, q.shape)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        driver = build(Path(tmp), design)
        t_build = time.perf_counter() - t0
        np.column_stack([poses, q, qd, qdd]).astype(float).tofile(Path(tmp) / "in.bin")
        run = subprocess.run([str(driver), str(args.n), str(args.passes), f"{tmp}/in.bin",
                              f"{tmp}/out.bin"], check=True, capture_output=True, text=True)
        raw = np.fromfile(Path(tmp) / "out.bin", dtype=np.uint8)
    values = raw[:70 * 8 * args.n].view(float).reshape(args.n, 70)
    status = raw[70 * 8 * args.n:].view(np.int32)
    timings = {line.split()[0]: (float(line.split()[1]), float(line.split()[2]))
               for line in run.stdout.splitlines()}

    dyn_ref = Dynamics(robot, jit=False)
    reference = {
        "ik": robot.ik(poses), "fk": poses, "jacobian": robot.tool_jacobian(q).reshape(-1, 25),
        "inverse_dynamics": dyn_ref.inverse_dynamics(q, qd, qdd),
        "mass_matrix": dyn_ref.mass_matrix(q).reshape(-1, 25),
        "gravity": dyn_ref.gravity_torques(q),
    }
    offsets = {"ik": 0, "fk": 5, "jacobian": 10, "inverse_dynamics": 35, "mass_matrix": 40,
               "gravity": 65}
    errors = {}
    for name, ref in reference.items():
        got = values[:, offsets[name]:offsets[name] + ref.shape[1]]
        errors[name] = float(np.abs(got - ref).max() / max(1.0, np.abs(ref).max()))

    dyn = Dynamics(robot)  # the toolkit's fastest path: compiled cache, else JIT
    dyn.inverse_dynamics(q[:2], qd[:2], qdd[:2])
    k = min(args.single, args.n)
    python = {
        "ik": (per_call(lambda: [robot.ik(x) for x in poses[:k]], k),
               per_call(lambda: robot.ik(poses), args.n)),
        "inverse_dynamics": (
            per_call(lambda: [dyn.inverse_dynamics(a, b, c) for a, b, c in
                              zip(q[:k], qd[:k], qdd[:k], strict=True)], k),
            per_call(lambda: dyn.inverse_dynamics(q, qd, qdd), args.n)),
    }
    print(f"hybrid5 generated C, design wu2017, {args.n:,} reachable states, build "
          f"{t_build:.1f} s (machine shared: timings are noisy)")
    print(f"{'function':<18}{'C wall us':>11}{'C cpu us':>10}{'max rel err':>13}"
          f"{'Python 1-call us':>18}{'ratio':>8}{'Python batch us':>17}{'ratio':>8}")
    for name, (wall, cpu) in timings.items():
        line = f"{name:<18}{1e6 * wall:>11.3f}{1e6 * cpu:>10.3f}{errors[name]:>13.1e}"
        if name in python:
            one, batch = python[name]
            line += f"{1e6 * one:>18.2f}{one / wall:>7.0f}x{1e6 * batch:>17.3f}{batch / wall:>7.1f}x"
        print(line)
    print(f"ik status 0 on {np.mean(status == 0):.1%} of the (reachable) states; targets: "
          f"ik <= 1 us ({'met' if timings['ik'][0] <= 1e-6 else 'NOT met'}), inverse_dynamics "
          f"<= 5 us ({'met' if timings['inverse_dynamics'][0] <= 5e-6 else 'NOT met'}) per call "
          "(wall)")
    return {"timings": timings, "errors": errors, "python": python}


if __name__ == "__main__":
    main()
