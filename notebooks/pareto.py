# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Honest optima, Pareto fronts and payload curves
#
# Three questions a designer asks of a synthesis result (docs/pareto.md): which bounds and
# constraints hold the optimum where it is, and what is each worth (IPOPT's multipliers); what
# does a larger workspace cost in cycle time (an epsilon-constraint Pareto front, checked by
# NSGA-II); and how does the cycle time grow with the payload, up to which mass (a datasheet
# curve). With `HYBRID5_QUICK=1` the front is short and coarse. Figures go to
# `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

from hybrid5.kinematics import Design
from hybrid5.optim import synthesis as sy
from hybrid5.studies import pareto as ps
from hybrid5.studies import payload as pl
from hybrid5.studies.cli.common import write_atomic

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)
WU = Design.load("wu2017")
CYLINDER = sy.PrescribedCylinder(0.3, 0.2, -0.70)

# %% [markdown]
# ## Active bounds and their prices
#
# The co-design (cycle time over R - r, L1, L2 and the gear ratio) in the default box. Each
# active bound, constraint and motion limit comes with d(cycle time)/d(limit): the roll's speed
# limit is the most expensive (every cycle has its 0.25 s floor), no design bound is active.

# %%
problem = sy.CycleProblem(WU, CYLINDER, k_min=0.3, n_gridpoints=20 if QUICK else 60,
                          centres=((0.0, 0.0, -0.8125),) if QUICK else None)
optimum = sy.solve_cycle(problem)
print(f"NLP cycle time {optimum.cycle_time:.6f} s at",
      {k: round(v, 4) for k, v in optimum.values.items()})
for line in optimum.multipliers.lines():
    print("  ", line)

# %% [markdown]
# ## The Pareto front: cycle time against the prescribed cylinder's radius
#
# Two warm-started chains of the cycle NLP on Dask, outward from the seed radius 0.3 m; every
# front design re-timed by the verified TOPP; NSGA-II's population on the same cluster as the
# cross-check. The figure marks the seed design (wu2017) and the two anchors.

# %%
if __name__ == "__main__":
    # quick: two levels, no population (the test suite runs the cross-check)
    config = (ps.ParetoConfig(levels=(0.3, 0.32), vary=("R-r", "L1", "gear"), n_gridpoints=10,
                              evaluation_gridpoints=40, generations=0)
              if QUICK else ps.ParetoConfig())
    front = ps.run_pareto(config)
    paths = ps.write_pareto(front, FIGURES / "pareto", write=write_atomic)
    print(f"{len(front.front)} non-dominated designs of {len(front.levels)} levels")
    if front.passed is not None:
        print(f"largest domination by NSGA-II {100 * max(front.margin):+.3f} % "
              f"(passed: {front.passed})")
    (FIGURES / "pareto.png").write_bytes(paths["plot"].read_bytes())

# %% [markdown]
# ## A smaller motor, a longer cycle; three objectives
#
# The arm motors' peak torque (motor side, N m) as the imposed objective, then the grid of
# cycle time against the radius with one curve per motor torque (docs/pareto.md).

# %%
if __name__ == "__main__":
    quick = dict(vary=("R-r", "L1", "gear"), n_gridpoints=10, evaluation_gridpoints=40,
                 generations=0)
    for name, config in (
            ("pareto_torque", ps.ParetoConfig(objectives=("cycle_time", "motor_torque"),
                                              levels=(3.0, 3.8), **quick) if QUICK
             else ps.ParetoConfig(objectives=("cycle_time", "motor_torque"))),
            ("pareto_grid", ps.ParetoConfig(
                objectives=("cycle_time", "workspace_radius", "motor_torque"),
                levels=(0.3, 0.32), levels2=(3.0, 3.8), **quick) if QUICK
             else ps.ParetoConfig(objectives=("cycle_time", "workspace_radius", "motor_torque")))):
        study = ps.run_pareto(config)
        paths = ps.write_pareto(study, FIGURES / name, write=write_atomic)
        print(f"{name}: {len(study.front)} non-dominated designs of {len(study.levels)}")
        (FIGURES / f"{name}.png").write_bytes(paths["plot"].read_bytes())

# %% [markdown]
# ## Payload curve
#
# The largest payload is where a torque limit can no longer hold the payload still somewhere on
# the move; the cycle time (2T + 2 x 50 ms dwell) grows without bound towards it.

# %%
ds = pl.payload_curve(pl.PayloadConfig(n_masses=4 if QUICK else 12,
                                       n_gridpoints=60 if QUICK else 300,
                                       jerk=False if QUICK else None))
print("largest payload", ds.attrs["limit_explained"])
print((1e3 * ds["cycle"]).round(1).to_series().to_string())
pl.plot_payload(ds).savefig(FIGURES / "payload.png", dpi=110)
