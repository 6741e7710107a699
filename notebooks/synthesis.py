# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Dimensional synthesis of the hybrid5 robot
#
# Find the most compact delta (smallest L1 + L2) whose workspace holds an upright cylinder of
# tool-tip positions (radius 0.3 m, height 0.2 m, top at z = -0.70 m, alpha = 0) within the drive
# range and the ball-joint cone, with inverse condition number >= 0.3 everywhere in it; compare
# with wu2017 (L1 + L2 = 1.05 m) and prove the optimum with a brute-force sweep on Dask and a
# 4x denser recheck. With `HYBRID5_QUICK=1` the sweep is coarse and the Pareto front short.
# Figures go to `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

from hybrid5.studies import synthesis as study

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

# %%
config = study.StudyConfig(points=6 if QUICK else 32, starts=2 if QUICK else 8,
                           pareto=(0.2, 0.3) if QUICK else study.PARETO_K,
                           confirm_resolution=0.1 if QUICK else 0.02)
problem = config.problem()


def main():
    result = study.run_study(config, FIGURES / "synthesis-work")
    s = result["summary"]
    opt, base = s["optimum"], s["base_design"]
    print(f"optimum L1 + L2 = {opt['objective']:.4f} m against {base['name']} "
          f"{base['objective']:.4f} m; binding: {opt['active']}")
    print(f"values: {opt['values']}")
    print(f"dense recheck on {s['recheck']['n_points']} points passed: {s['recheck']['passed']}")
    sw = s["sweep"]
    print(f"sweep best {sw['best']['objective']:.4f} m of {sw['n_designs']} designs; IPOPT "
          f"at least as good: {sw['ipopt_at_least_as_good']}; {sw['speedup_cpu']:.1f}x faster")
    print("workspace map confirms the cylinder:", s["workspace_confirmation"]["confirmed"])
    study.plot_study(result, problem, FIGURES / "synthesis.png")


# %% Dask starts worker processes: run under the main guard
if __name__ == "__main__":
    main()
