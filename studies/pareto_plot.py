"""The figure of a Pareto front (:func:`plot_front`, for :mod:`hybrid5.studies.pareto`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hybrid5.kinematics.files import atomic_path
from hybrid5.optim.synthesis import pareto as pf

__all__ = ["LABELS", "plot_front"]

#: Axis labels of the objectives.
LABELS = {"cycle_time": "standard-cycle time (s)",
          "workspace_radius": "prescribed-cylinder radius (m)", "length": "L1 + L2 (m)",
          "motor_torque": "arm motors' peak torque (N m, motor side)",
          "first_frequency": "lowest first natural frequency (Hz)"}


def plot_front(study, path: str | Path) -> Path:
    """Cycle time against the first imposed objective: the IPOPT front (NLP and verified times;
    with three objectives one curve per level of the second), the NSGA-II population, the seed
    design and the anchors."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    cfg = study.config
    x_name = cfg.imposed[0]
    fig = Figure(figsize=(10, 5.4))
    ax = fig.add_subplot(1, 1, 1)
    pop = study.population
    if pop is not None:
        ok = pop["feasible"]
        ax.plot(pop["F"][ok, 1], 1e3 * pop["F"][ok, 0], "o", ms=3.5, color="0.65", zorder=1,
                label=f"NSGA-II final population ({int(ok.sum())} feasible)")
    if study.front:
        F = study.front_objectives(timed=True)
        N = study.front_objectives(timed=False)
        if len(cfg.imposed) == 1:
            groups = [(f"IPOPT front ({len(study.front)} designs)", np.arange(len(F)),
                       "tab:blue")]
        else:
            g_name, unit = cfg.imposed[1], pf.PARETO_OBJECTIVES[cfg.imposed[1]][1]
            by = np.array([p.imposed[g_name] for p in study.front])
            colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, len(cfg.levels2)))
            groups = [(f"{g_name.replace('_', ' ')} {v:g} {unit} ({int((by == v).sum())})",
                       np.flatnonzero(by == v), c) for v, c in zip(cfg.levels2, colours,
                                                                 strict=True) if (by == v).any()]
        # the verified times are the yardstick (solid); the NLP's, conservative by O(grid), dashed
        for label, idx, colour in groups:
            ax.plot(F[idx, 1], 1e3 * F[idx, 0], "s-", ms=4, mfc="none", lw=1.2, color=colour,
                    zorder=3, label=f"{label}, verified TOPP")
            ax.plot(N[idx, 1], 1e3 * N[idx, 0], "--", color=colour, lw=0.8, zorder=2)
        ax.plot([], [], "--", color="0.2", lw=0.8, label="the same, NLP time")
        # the anchors in the legend, not as text on the data
        for (name, i), marker in zip(study.anchors.items(), "Do^", strict=False):
            ax.plot(F[i, 1], 1e3 * F[i, 0], marker, ms=11, mfc="none", mew=2, color="tab:red",
                    zorder=4, label=f"anchor: best {name.replace('_', ' ')}")
    seed = study.seed_point
    if math.isfinite(seed["cycle_time"]):
        ax.plot(seed["objectives"][x_name], 1e3 * seed["cycle_time"], "*", ms=14, zorder=5,
                color="tab:green", label=f"seed design {seed['design']} (verified TOPP)")
    ax.set_xlabel(LABELS[x_name])
    ax.set_ylabel("standard-cycle time (ms)")
    verdict = "" if study.passed is None else (
        f"NSGA-II cross-check: no IPOPT point dominated by > {100 * cfg.tolerance:g} %"
        if study.passed else f"NSGA-II cross-check: some IPOPT point dominated by > "
        f"{100 * cfg.tolerance:g} %")
    held = "" if cfg.min_frequency is None else f", every f1 >= {cfg.min_frequency:g} Hz"
    third = "" if len(cfg.imposed) == 1 else f", one curve per {cfg.imposed[1].replace('_', ' ')}"
    ax.set_title(f"Co-design front: cycle time vs {x_name.replace('_', ' ')}{third}{held}\n"
                 f"{verdict}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
