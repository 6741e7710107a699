# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Workspace and cycle-time maps of `wu2017`
#
# The workspace map gives, on a grid of tool-tip positions with the wrist at fixed
# $(\alpha, \beta)$: reachability and the failing condition, the inverse condition number of
# the delta Jacobian, the acceleration capability $a_\max$ (radius of the ball of tool-tip
# accelerations reachable from rest within the peak joint torques, gravity included), the
# reachable swing interval with the tool tip held, and the static torque margin. The
# cycle-time map times the standard 25/305/25 mm cycle at every centre of a horizontal grid.
# Both run in chunks on Dask. Set `HYBRID5_QUICK=1` for a coarse, fast run. Figures are saved to
# `$HYBRID5_FIGURES` (default `figures/`). Dask's worker processes import this file again when
# it runs as a script, so the work is in functions called under the `__main__` guard at the end.

# %%
import os
from pathlib import Path

from hybrid5.kinematics import Design, Robot
from hybrid5.studies import cyclemap as cm
from hybrid5.studies import plots, sweep
from hybrid5.studies import workspace as ws

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
design = Design.load("wu2017")
robot = Robot(design)

# %% [markdown]
# ## The workspace map
# Default bounds: a box around every reachable tool tip, checked to have no reachable node on
# its faces.

# %%
def workspace_map():
    config = ws.WorkspaceConfig.make(robot, alpha=0.0, beta=0.0,
                                     resolution=0.04 if QUICK else 0.01)
    print(config.grid)
    with sweep.dask_client(n_workers=2, processes=not QUICK) as client:
        wsmap = ws.workspace_map(design, config, client=client)
    summary = ws.summarize(wsmap, k_min=0.3, a_req=5 * 9.80665)
    print(ws.describe(summary))
    return wsmap, summary


# %% [markdown]
# ## Slices: xy at the busiest height, xz at y = 0

# %%
def slices(wsmap):
    return (plots.slice_figure(wsmap, z=plots.busiest_z(wsmap)),
            plots.slice_figure(wsmap, y=0.0))


# %% [markdown]
# ## The torque-limited workspace (1/κ ≥ 0.3, a_max ≥ 5 g) and its largest cylinder

# %%
def region(wsmap, summary):
    mask = ws.region_mask(wsmap, 0.3, 5 * 9.80665)
    ax = plots.plot_region_3d(wsmap, mask, summary=summary)
    print("saved", *plots.save_workspace_plots(wsmap, FIGURES, summary=summary, mask=mask))
    return ax.figure


# %% [markdown]
# ## Cycle-time map at z = -0.85 m

# %%
def cycle_map():
    cyc_config = cm.CycleConfig.make(robot, z=-0.85, resolution=0.15 if QUICK else 0.05)
    with sweep.dask_client(n_workers=2, processes=not QUICK) as client:
        cycmap = cm.cycle_map(design, cyc_config, client=client)
    ok = cycmap["status"].values == int(cm.CycleStatus.OK)
    times = cycmap["cycle_time"].values[ok]
    print(f"cycle time {times.min():.4f} .. {times.max():.4f} s at {ok.sum()} of {ok.size} "
          "centres")
    print("saved", plots.save_cyclemap_plot(cycmap, FIGURES))
    return plots.plot_cycle_map(cycmap).figure


# %% Dask starts worker processes: run under the main guard
if __name__ == "__main__":
    wsmap, summary = workspace_map()
    fig_xy, fig_xz = slices(wsmap)
    fig_region = region(wsmap, summary)
    fig_cycle = cycle_map()
