"""The report's section "Calibration and tolerances" (:mod:`.calibration`, :mod:`.tolerance`),
registered in :data:`.report_sections.SECTIONS` after the workspace map.

A simulated as-built robot of issue 15 (lengths within +-1 mm, angles and encoder zeros within
+-0.3 deg, 60 poses measured with 10 um noise) is calibrated and cross-validated; chosen
(D-optimal) and random poses are compared on held-out poses at equal N; the same tolerances are
propagated to the tool tip over the workspace. Quick mode: one robot in the comparison, 300
Monte Carlo draws on a coarse grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.optim.calibration import candidate_joints

from .calibration import (
    compare_pose_selection,
    plot_errors,
    plot_residual_histograms,
    run_calibration,
    simulate_as_built,
    simulate_measurements,
)
from .report_base import Numbers, ReportConfig, Section, table
from .tolerance import ToleranceSpec, plot_map, plot_ranking, tolerance_map

#: Poses and tracker noise of the simulated measurement (issue 15).
POSES, NOISE = 60, 1e-5
#: Poses of the chosen-against-random comparison.
COMPARISON_POSES = 40


@dataclass(frozen=True)
class CalibrationNumbers(Numbers):
    """Key numbers of the calibration section (m unless said).

    Attributes
    ----------
    rms_before, rms_after : float
        Tool-tip RMS error over the measured poses, nominal and calibrated model.
    held_out_rms, held_out_max : float
        5-fold cross-validation.
    rank : int
        Identifiable parameter combinations of the 27.
    unidentifiable : list of str
        The parameters kept nominal.
    chosen_rms, random_rms : float
        Mean held-out RMS error after calibrating on 40 chosen / 40 random poses.
    claimable_p95 : float
        Worst 95th-percentile tool-tip error over the grid of the uncalibrated robot.
    top_tolerance : str
        The tolerance with the largest share of the mean-square error.
    seed_claim : float
        The seed's claimed accuracy (0.1 mm).
    """

    rms_before: float
    rms_after: float
    held_out_rms: float
    held_out_max: float
    rank: int
    unidentifiable: list[str]
    chosen_rms: float
    random_rms: float
    claimable_p95: float
    top_tolerance: str
    seed_claim: float


def _spec(quick: bool) -> ToleranceSpec:
    return ToleranceSpec.from_dict({
        "tolerances": {"base_radius": 1e-3, "base_azimuth": 0.0052360, "platform_radius": 1e-3,
                       "platform_azimuth": 0.0052360, "L1": 1e-3, "L2": 1e-3,
                       "encoder_offset": 0.0052360, "swing_centre": 1e-3, "tool_length": 1e-3},
        "samples": 300 if quick else 2000,
        "grid": {"x": [-0.3, 0.3, 7 if quick else 13], "y": [-0.3, 0.3, 7 if quick else 13],
                 "z": [-0.9, -0.9, 1]}})


def section_calibration(config: ReportConfig) -> Section:
    design = Design.load(config.design).with_as_built(None)
    rng = np.random.default_rng(2017)
    truth = simulate_as_built(design, rng)
    joints = candidate_joints(Robot(design), POSES, rng)
    study = run_calibration(design, joints, simulate_measurements(truth, joints, NOISE, rng))
    cal = study.calibration
    compare = compare_pose_selection(design, COMPARISON_POSES, robots=1 if config.quick else 3,
                                     seed=1)
    ds = tolerance_map(design, _spec(config.quick))
    top = str(ds["tolerance"].values[int(np.argmax(ds["share"].values))])
    n = CalibrationNumbers(
        rms_before=cal.rms_before, rms_after=cal.rms_after, held_out_rms=study.held_out_rms,
        held_out_max=study.held_out_max, rank=cal.identifiability.rank,
        unidentifiable=list(cal.identifiability.unidentifiable),
        chosen_rms=float(compare.chosen_rms.mean()), random_rms=float(compare.random_rms.mean()),
        claimable_p95=ds.attrs["claimable_accuracy_m"], top_tolerance=top,
        seed_claim=ds.attrs["seed_claim_m"])
    order = np.argsort(-ds["share"].values)
    rows = [[str(ds["tolerance"].values[k]), f"{100 * ds['share'].values[k]:.1f} %",
             f"{1e3 * ds['rms_contribution'].values[k]:.3f}"] for k in order]
    text = f"""\
A simulated as-built {design.name} (every length within +-1 mm, azimuths and encoder zeros within
+-0.3 deg), measured at {POSES} random poses with {NOISE * 1e6:g} um tracker noise and calibrated
by `hybrid5 calibrate` (robust least squares of the {n.rank} identifiable parameters of 27; kept
nominal: {", ".join(n.unidentifiable)}): tool-tip RMS error **{1e3 * n.rms_before:.3f} mm before,
{1e3 * n.rms_after:.4f} mm after**; held out (5-fold cross-validation) {1e3 * n.held_out_rms:.4f}
mm RMS, {1e3 * n.held_out_max:.4f} mm at most. At equal N = {COMPARISON_POSES}, poses chosen
D-optimally give a held-out RMS of {1e6 * n.chosen_rms:.1f} um against {1e6 * n.random_rms:.1f} um
for random ones (O1 {compare.chosen_o1:.3f} against {compare.random_o1:.3f}).

Uncalibrated, the same tolerances ({ds.attrs["samples"]} Monte Carlo draws, uniform) give a 95th
percentile tool-tip error of up to **{1e3 * n.claimable_p95:.2f} mm** over the grid at z = -0.9 m:
the seed's claimed 0.1 mm needs either tolerances {1e3 * n.claimable_p95 / 0.1:.0f} times tighter
or a calibration. The tolerances ranked by their share of the mean-square error:

{table(["tolerance", "share", "RMS contribution (mm)"], rows)}
"""
    figures = {"calibration_errors": plot_errors(study).figure,
               "calibration_residuals": plot_residual_histograms(study).figure,
               "tolerance_map": plot_map(ds).figure, "tolerance_ranking": plot_ranking(ds).figure}
    return Section("calibration", "Calibration and tolerances", text, figures,
                   {"tolerance": ds, "calibrated": cal.design}, n)
