"""The report's section "Stiffness and first natural frequency" (:mod:`hybrid5.kinematics.stiffness`).

Registered in :data:`.report_sections.SECTIONS`. A horizontal slice of the workspace at the
standard cycle's height, wrist straight down: the first natural frequency and the smallest tool
stiffness at every reachable node, the deflection under a tool load at the centre, and the two
checks (exact equilibrium against :math:`K^{-1}W`, MuJoCo free vibration against :math:`f_1`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.stiffness import Stiffness
from hybrid5.kinematics.vibration import free_vibration

from .report_base import Numbers, ReportConfig, Section, table

#: Height of the slice (m), the standard cycle's.
SLICE_Z = -0.85
#: The vendors' rule for a support structure (Hz).
F_MIN = 17.0
#: Tool load of the deflection example (N, along -z) and of the equilibrium check (N).
TOOL_LOAD, CHECK_LOAD = 10.0, 1e-2
QUICK_NODES, FULL_NODES = 21, 41


@dataclass(frozen=True)
class StiffnessNumbers(Numbers):
    """Stiffness and frequency numbers.

    Attributes
    ----------
    centre_frequencies_hz : list of float
        The five natural frequencies at ``(0, 0, -0.85)`` m, wrist down (Hz).
    min_frequency_hz, max_frequency_hz : float
        Range of the first frequency over the reachable slice nodes (Hz).
    share_above_f_min : float
        Share of the reachable nodes with ``f1 >= 17 Hz`` (-).
    min_stiffness_n_per_m : float
        Smallest translational tool stiffness over the slice (N/m).
    centre_deflection_m : list of float
        Tool-tip deflection at the centre under 10 N down (m).
    equilibrium_error : float
        Relative difference of the exact equilibrium and ``K^-1 W`` at the centre (-).
    mujoco_frequency_hz, mujoco_relative_error : float
        Free vibration in MuJoCo (rigid links, joint springs) and its difference from ``f1``.
    mujoco_compliant_relative_error : float
        The same with every element a MuJoCo spring (full report only; NaN in quick mode).
    """

    centre_frequencies_hz: list[float]
    min_frequency_hz: float
    max_frequency_hz: float
    share_above_f_min: float
    min_stiffness_n_per_m: float
    centre_deflection_m: list[float]
    equilibrium_error: float
    mujoco_frequency_hz: float
    mujoco_relative_error: float
    mujoco_compliant_relative_error: float


def frequency_slice(stiffness: Stiffness, half_width: float, nodes: int, z: float = SLICE_Z):
    """``(x, y, f1, k_min)`` on a square slice at height ``z``: axes (n,), fields (n, n) (Hz,
    N/m), NaN where unreachable; one batch call each."""
    robot = stiffness.robot
    x = np.linspace(-half_width, half_width, nodes)
    xx, yy = np.meshgrid(x, x, indexing="ij")
    poses = np.column_stack([xx.ravel(), yy.ravel(), np.full(xx.size, z), np.zeros((xx.size, 2))])
    ok = robot.reachability(poses).reachable
    f1, kmin = np.full(xx.size, np.nan), np.full(xx.size, np.nan)
    joints = robot.ik(poses[ok])
    f1[ok] = stiffness.frequencies(joints)[:, 0]
    kmin[ok] = np.linalg.eigvalsh(stiffness.translational(joints))[:, 0]
    return x, x, f1.reshape(xx.shape), kmin.reshape(xx.shape)


def plot_frequency_slice(x, y, f1, kmin, *, title: str, f_min: float = F_MIN):
    """Two panels: the first frequency (Hz) with the ``f_min`` contour, the smallest stiffness
    (N/µm). Returns the figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    extent = [1e3 * x[0], 1e3 * x[-1], 1e3 * y[0], 1e3 * y[-1]]
    for ax, field, label in ((axes[0], f1, "first natural frequency f1 (Hz)"),
                             (axes[1], 1e-6 * kmin, "smallest tool stiffness (N/µm)")):
        im = ax.imshow(field.T, origin="lower", extent=extent, cmap="viridis")
        fig.colorbar(im, ax=ax, label=label)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_facecolor("0.85")  # unreachable nodes (NaN) show grey
    if np.nanmin(f1) < f_min < np.nanmax(f1):
        axes[0].contour(1e3 * x, 1e3 * y, f1.T, levels=[f_min], colors="white", linewidths=1.5)
    axes[0].set_title(f"f1; white line: {f_min:g} Hz; grey: unreachable")
    axes[1].set_title("min eigenvalue of the translational stiffness")
    fig.suptitle(title)
    return fig


def _compliant(n: StiffnessNumbers) -> str:
    if math.isnan(n.mujoco_compliant_relative_error):
        return " (The full report also runs MuJoCo with every element compliant.)"
    return (f" With every element a MuJoCo spring (slides for the bending and the forearms, "
            f"released from a static load along the first mode) the difference is "
            f"{100 * n.mujoco_compliant_relative_error:+.2f} %: there the arms' mass does not "
            f"follow their bending, which the model's massless elements put on the rigid motion.")


def section_stiffness(config: ReportConfig) -> Section:
    design = Design.load(config.design)
    robot = Robot(design)
    stiffness = Stiffness(robot)
    x, y, f1, kmin = frequency_slice(stiffness, 0.4, QUICK_NODES if config.quick else FULL_NODES)
    centre = robot.ik([0.0, 0.0, SLICE_Z, 0.0, 0.0])
    freqs = stiffness.frequencies(centre)
    load = np.array([0.0, 0.0, -TOOL_LOAD, 0.0, 0.0])
    deflection = stiffness.deflection(centre, load)
    small = load * CHECK_LOAD / TOOL_LOAD
    exact = stiffness.equilibrium(centre, small).deflection
    linear = stiffness.deflection(centre, small)
    run = free_vibration(design, centre)
    compliant = (math.nan if config.quick
                 else free_vibration(design, centre, links="compliant").relative_error)
    reach = ~np.isnan(f1)
    n = StiffnessNumbers(
        centre_frequencies_hz=freqs.tolist(), min_frequency_hz=float(np.nanmin(f1)),
        max_frequency_hz=float(np.nanmax(f1)),
        share_above_f_min=float(np.mean(f1[reach] >= F_MIN)),
        min_stiffness_n_per_m=float(np.nanmin(kmin)), centre_deflection_m=deflection.tolist(),
        equilibrium_error=float(np.linalg.norm(exact - linear) / np.linalg.norm(linear)),
        mujoco_frequency_hz=run.frequency, mujoco_relative_error=run.relative_error,
        mujoco_compliant_relative_error=compliant)
    p = stiffness.params
    rows = [["drive (theta1..3, alpha, beta)", ", ".join(f"{v:g}" for v in p.drive), "N·m/rad"],
            ["arm bending EI, in / out of plane", f"{p.arm_bending:g} / {p.arm_lateral_bending:g}",
             "N·m²"],
            ["forearm rod EA (two rods)", f"{p.forearm_axial:g}", "N"],
            ["ball joint, along the rod", f"{p.ball_joint:g}", "N/m"]]
    source = "the design's `[stiffness]` table" if design.stiffness else "the documented defaults"
    text = f"""\
Elastostatic model (virtual springs at the drives, the arms' bending in and out of their plane,
the forearm rods and their ball joints; `hybrid5.kinematics.stiffness`) with {source}:

{table(["element", "stiffness", "unit"], rows)}

At the centre (0, 0, {1e3 * SLICE_Z:g}) mm, wrist straight down, the natural frequencies are
{", ".join(f"{f:.1f}" for f in n.centre_frequencies_hz)} Hz, and 10 N down on the tool moves the
tip by ({", ".join(f"{1e6 * d:.1f}" for d in n.centre_deflection_m[:3])}) µm. Over the reachable
part of the slice at z = {1e3 * SLICE_Z:g} mm the first frequency ranges from
{n.min_frequency_hz:.1f} to {n.max_frequency_hz:.1f} Hz; {100 * n.share_above_f_min:.0f} % of the
reachable nodes meet the vendors' {F_MIN:g} Hz (figure, white line). The smallest tool stiffness
on the slice is {1e-6 * n.min_stiffness_n_per_m:.3g} N/µm.

Checks: the exact equilibrium under {CHECK_LOAD:g} N (Newton on the elastic energy, nothing
linearised) agrees with K⁻¹W to {n.equilibrium_error:.1e} relative; MuJoCo's free vibration of
the rigid bodies on the same joint springs (links rigid) swings at {n.mujoco_frequency_hz:.3f} Hz,
{100 * n.mujoco_relative_error:+.4f} % from the model's first frequency of that case.{_compliant(n)} Gravity
preload is not in the model; the masses are the rigid model's without the rotors (held by the
servos behind the gear springs).
"""
    fig = plot_frequency_slice(x, y, f1, kmin, title=f"Design {design.name}: first natural "
                               f"frequency and tool stiffness at z = {1e3 * SLICE_Z:g} mm, wrist "
                               "down")
    return Section("stiffness", "Stiffness and first natural frequency", text,
                   {"stiffness_slice": fig}, {}, n)
