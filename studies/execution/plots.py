"""Figures of closed-loop runs: the tool-tip tracking error and the drives' torque use over time.

Each function takes runs (:class:`.simulate.SimulationResult`) by label and returns the matplotlib
figure; nothing is shown or saved here.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

#: Colours of successive runs.
COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")


def plot_tracking(runs: Mapping[str, object], *, title: str | None = None,
                  targets: tuple[float, float] | None = (0.5e-3, 0.05e-3)):
    """Tool-tip tracking error (log scale, mm) and torque use (% of the peak) over time.

    Parameters
    ----------
    runs : mapping of str to SimulationResult
        Labelled runs, drawn over each other; the motion's end of each is a dashed line, the
        settling instant a dotted one.
    title : str, optional
        Figure title.
    targets : (during, settled) in m, optional
        Error targets drawn as grey lines (default 0.5 mm during the motion, 0.05 mm settled).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 4.2), layout="constrained")
    err_ax, use_ax = fig.subplots(1, 2)
    for (label, run), colour in zip(runs.items(), COLOURS, strict=False):
        ds, tr = run.dataset, run.tracking
        t = 1e3 * ds["time"].values
        error = 1e3 * ds["tool_error"].values
        err_ax.semilogy(t, np.where(error > 0, error, np.nan), color=colour, lw=1.3,
                        label=f"{label}: max {1e3 * tr.max_error_m:.3g} mm, "
                              f"{1e3 * tr.settled_error_m:.2g} mm after {1e3 * tr.settle_s:g} ms")
        use = np.abs(ds["tau"].values) / np.asarray(tr.torque_limit_Nm)
        use_ax.plot(t, 100 * use[:, :3].max(axis=1), color=colour, lw=1.3,
                    label=f"{label}: saturated {1e3 * tr.saturation_time_s:.0f} ms")
        for ax in (err_ax, use_ax):
            ax.axvline(1e3 * tr.motion_end_s, color=colour, ls="--", lw=0.8)
            ax.axvline(1e3 * (tr.motion_end_s + tr.settle_s), color=colour, ls=":", lw=0.8)
    if targets is not None:
        for value, name in zip(targets, ("during motion", "settled"), strict=True):
            err_ax.axhline(1e3 * value, color="0.5", lw=0.8, ls="-.")
            err_ax.annotate(f"target {name}, {1e3 * value:g} mm", (0.01, 1e3 * value),
                            xycoords=("axes fraction", "data"), va="bottom", fontsize=8,
                            color="0.35")
    # the runs start on the reference (error ~1e-13 mm): start the scale at the errors that count
    low = min(np.nanpercentile(np.where(r.dataset["tool_error"].values > 0,
                                        r.dataset["tool_error"].values, np.nan), 5)
              for r in runs.values())
    err_ax.set_ylim(bottom=10 ** np.floor(np.log10(1e3 * low)))
    err_ax.set(xlabel="time (ms)", ylabel="tool-tip tracking error (mm)",
               title="Tracking error (dashed: motion ends; dotted: + settling time)")
    use_ax.set(xlabel="time (ms)", ylabel="largest drive-arm torque (% of peak)",
               title="Torque use of the drive arms (theta1..3)", ylim=(0, 110))
    for ax in (err_ax, use_ax):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), fontsize=8, frameon=False)
    if title:
        fig.suptitle(title)
    return fig
