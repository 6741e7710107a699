"""Calibration study: simulated as-built robots, measurements, the fit, cross-validation and the
comparison of chosen against random poses.

:func:`run_calibration` fits a design to measurements (:func:`hybrid5.optim.calibration.calibrate`)
and cross-validates it (k folds: fit on the others, predict the held-out tool tips);
:func:`simulate_as_built` and :func:`simulate_measurements` make the test robots of issue 15
(lengths within +-1 mm, angles and encoder zeros within +-0.3 deg, 10 um tracker noise);
:func:`compare_pose_selection` measures chosen (D-optimal) against random poses on the held-out
error at equal N. Plots take and return matplotlib objects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.as_built import PARAMETER_KINDS, AsBuilt
from hybrid5.optim.calibration import (
    DEFAULT_NOISE,
    Calibration,
    calibrate,
    candidate_joints,
    identifiability,
    parameter_scales,
    parameter_vector,
    predicted_error,
    select_poses,
    tip_jacobian,
    tips,
)

#: The columns of ``measurements.csv``: commanded joints (rad) and the measured tool tip (m).
MEASUREMENT_COLUMNS = ("theta1", "theta2", "theta3", "alpha", "beta", "x", "y", "z")
#: Tolerances of the simulated robots (issue 15): lengths (m) and angles (rad), half-widths.
LENGTH_TOLERANCE, ANGLE_TOLERANCE = 1e-3, math.radians(0.3)
#: Poses over which the model's structural rank is taken.
RANK_POSES = 200


def measurement_csv(joints, measured) -> str:
    """CSV text of joints (N, 5) and tips (N, 3), SI headers (``theta1_rad``, ``x_m``)."""
    header = [f"{n}_rad" for n in MEASUREMENT_COLUMNS[:5]] + [f"{n}_m" for n in "xyz"]
    rows = np.column_stack([joints, measured])
    return "\n".join([",".join(header), *(",".join(repr(float(v)) for v in r) for r in rows)]) + "\n"


def simulate_as_built(design: Design, rng: np.random.Generator, *,
                      length_tolerance: float = LENGTH_TOLERANCE,
                      angle_tolerance: float = ANGLE_TOLERANCE) -> Design:
    """A random as-built robot: every parameter uniform within +-tolerance of nominal."""
    half = np.array([length_tolerance if k == "length" else angle_tolerance for k in PARAMETER_KINDS])
    v = parameter_vector(design.with_as_built(None)) + rng.uniform(-1.0, 1.0, half.size) * half
    return design.with_as_built(AsBuilt.from_vector(v, design.geometry, design.limits))


def simulate_measurements(true_design: Design, joints, noise: float,
                          rng: np.random.Generator) -> np.ndarray:
    """Tool tips (N, 3) (m) of the as-built robot at commanded joints, plus Gaussian noise."""
    exact = tips(joints, parameter_vector(true_design))
    return exact + rng.normal(0.0, noise, exact.shape)


@lru_cache(maxsize=4)
def _structural_rank(design_toml: str) -> int:
    design = Design.from_toml(design_toml)
    joints = candidate_joints(Robot(design), RANK_POSES, np.random.default_rng(0))
    return identifiability(joints, parameter_vector(design)).rank


def structural_rank(design: Design) -> int:
    """Rank of the error model over the workspace (:data:`RANK_POSES` random poses)."""
    return _structural_rank(design.with_as_built(None).to_toml())


@dataclass(frozen=True)
class CalibrationStudy:
    """A calibration with its cross-validation.

    Attributes
    ----------
    calibration : Calibration
        The fit on every measurement.
    held_out : (N, 3) array
        Measured minus predicted tool tip (m) of each pose, predicted by the fit of its fold's
        complement (NaN for outliers).
    folds : int
    """

    calibration: Calibration
    held_out: np.ndarray
    folds: int

    @property
    def held_out_rms(self) -> float:
        """Held-out tool-tip RMS error (m)."""
        ok = np.isfinite(self.held_out[:, 0])
        return float(np.sqrt(np.mean(np.sum(self.held_out[ok] ** 2, axis=1))))

    @property
    def held_out_max(self) -> float:
        """Largest held-out tool-tip error (m)."""
        return float(np.nanmax(np.linalg.norm(self.held_out, axis=1)))

    def text(self) -> str:
        """The plain-text report of ``hybrid5 calibrate``."""
        cal = self.calibration
        norms_b = np.linalg.norm(cal.residual_before, axis=1)
        norms_a = np.linalg.norm(cal.residual_after, axis=1)
        lines = [
            f"measurements: {cal.outliers.size} poses, {int(cal.outliers.sum())} outlier(s)",
            f"tool-tip error before: RMS {cal.rms_before * 1e3:.4f} mm, max "
            f"{norms_b[~cal.outliers].max() * 1e3:.4f} mm",
            f"tool-tip error after:  RMS {cal.rms_after * 1e3:.4f} mm, max "
            f"{norms_a[~cal.outliers].max() * 1e3:.4f} mm (noise estimate {cal.sigma * 1e6:.3g} um)",
            f"held-out ({self.folds}-fold cross-validation): RMS {self.held_out_rms * 1e3:.4f} mm, "
            f"max {self.held_out_max * 1e3:.4f} mm",
            "", cal.identifiability.text(), "",
            f"{'parameter':<26} {'nominal':>14} {'estimate':>14} {'std error':>11} unit"]
        for name, nom, est, err in zip(cal.names, cal.nominal, cal.estimate, cal.std_error,
                                       strict=True):
            angle = "azimuth" in name or "encoder" in name
            scale, unit = (180.0 / math.pi, "deg") if angle else (1e3, "mm")
            lines.append(f"{name:<26} {nom * scale:>14.6f} {est * scale:>14.6f} "
                         f"{err * scale:>11.2e} {unit}")
        for r in np.flatnonzero(cal.outliers):
            lines.append(f"outlier: row {r}, residual {norms_b[r] * 1e3:.4f} mm before, "
                         f"{norms_a[r] * 1e3:.4f} mm after calibration")
        return "\n".join(lines) + "\n"


def run_calibration(design: Design, joints, measured, *, noise: float = DEFAULT_NOISE,
                    folds: int = 5, seed: int = 0) -> CalibrationStudy:
    """Fit ``design`` to the measurements and cross-validate over ``folds`` folds (>= 2).

    Each fold is fitted on the other poses (the outliers of the full fit left out) and predicts
    its own; a fold whose complement is too small to identify the parameters is an
    :class:`InvalidInputError` (use fewer folds or more poses).
    """
    if isinstance(folds, bool) or not isinstance(folds, int) or folds < 2:
        raise InvalidInputError(f"folds = {folds!r}: must be an integer >= 2")
    rank = structural_rank(design)
    cal = calibrate(design, joints, measured, noise=noise, structural_rank=rank)
    q, tip = np.asarray(joints, dtype=float), np.asarray(measured, dtype=float)
    good = np.flatnonzero(~cal.outliers)
    train = good.size - -(-good.size // folds)
    if train < rank:
        raise InvalidInputError(
            f"{folds}-fold cross-validation of {good.size} good poses fits on {train} poses, fewer "
            f"than the {rank} identifiable parameters: use fewer folds or measure more poses")
    assign = np.random.default_rng(seed).permutation(good.size) % folds
    held = np.full(tip.shape, np.nan)
    for k in range(folds):
        test, train = good[assign == k], good[assign != k]
        fold = calibrate(design, q[train], tip[train], noise=noise, structural_rank=rank)
        held[test] = tip[test] - tips(q[test], parameter_vector(fold.design))
    return CalibrationStudy(calibration=cal, held_out=held, folds=folds)


@dataclass(frozen=True)
class MeasurementPlan:
    """Poses to measure, chosen from random candidates.

    Attributes
    ----------
    joints : (N, 5) array
        Commanded joints (rad), in the order chosen.
    criterion : str
        ``"D"`` or ``"E"``.
    o1, o3 : float
        Observability indices of the chosen set (:class:`~hybrid5.optim.calibration.Identifiability`).
    predicted_rms : float
        First-order predicted held-out tool-tip RMS error (m) after calibrating on them, for the
        stated tracker noise, over other random poses.
    random_predicted_rms : float
        The same for as many random candidates, for comparison.
    """

    joints: np.ndarray
    criterion: str
    o1: float
    o3: float
    predicted_rms: float
    random_predicted_rms: float

    def csv(self) -> str:
        """The plan as a CSV of joints with ``#`` metadata lines (the measurements file, without
        the measured ``x, y, z`` yet)."""
        header = ",".join(f"{n}_rad" for n in MEASUREMENT_COLUMNS[:5])
        lines = [f"# hybrid5 calibration poses: {self.joints.shape[0]} poses, {self.criterion}-optimal",
                 f"# O1 = {self.o1:.6g}, O3 = {self.o3:.6g}; predicted held-out RMS "
                 f"{self.predicted_rms:.6g} m ({self.random_predicted_rms:.6g} m for random poses)",
                 header, *(",".join(repr(float(v)) for v in row) for row in self.joints)]
        return "\n".join(lines) + "\n"


def plan_measurements(design: Design, n_poses: int, *, criterion: str = "D",
                      noise: float = DEFAULT_NOISE, candidates: int = 1000,
                      seed: int = 0) -> MeasurementPlan:
    """``n_poses`` poses chosen greedily (:func:`hybrid5.optim.calibration.select_poses`) from
    ``candidates`` random reachable ones, with their indices and predicted held-out error."""
    rank = structural_rank(design)
    if isinstance(n_poses, bool) or not isinstance(n_poses, int) or n_poses < rank:
        raise InvalidInputError(f"n_poses = {n_poses!r}: at least the {rank} identifiable "
                                f"parameters are needed")
    if isinstance(candidates, bool) or not isinstance(candidates, int) or candidates < n_poses:
        raise InvalidInputError(f"candidates = {candidates!r}: must be an integer >= n_poses")
    rng = np.random.default_rng(seed)
    robot = Robot(design)
    v0 = parameter_vector(design)
    pool = candidate_joints(robot, candidates, rng)
    free = identifiability(pool, v0).free_index
    jac = tip_jacobian(pool, v0)[:, :, free] * parameter_scales()[free]
    chosen = select_poses(jac, n_poses, criterion=criterion, noise=noise)
    random = rng.choice(candidates, n_poses, replace=False)
    test = candidate_joints(robot, 300, rng)
    test_jac = tip_jacobian(test, v0)[:, :, free] * parameter_scales()[free]
    ident = identifiability(pool[chosen], v0)
    return MeasurementPlan(joints=pool[chosen], criterion=criterion, o1=ident.o1, o3=ident.o3,
                           predicted_rms=predicted_error(jac[chosen], test_jac, noise),
                           random_predicted_rms=predicted_error(jac[random], test_jac, noise))


@dataclass(frozen=True)
class PoseSelectionComparison:
    """Chosen against random poses at equal N, over several simulated robots.

    Attributes
    ----------
    n_poses : int
    chosen_rms, random_rms : (robots,) arrays
        Held-out tool-tip RMS error (m) after calibrating on chosen / random poses, measured on
        the same held-out poses of each robot.
    chosen_o1, random_o1 : float
        Observability index O1 of the two pose sets.
    predicted_chosen, predicted_random : float
        First-order predicted held-out RMS error (m) for the tracker noise
        (:func:`hybrid5.optim.calibration.predicted_error`).
    """

    n_poses: int
    chosen_rms: np.ndarray
    random_rms: np.ndarray
    chosen_o1: float
    random_o1: float
    predicted_chosen: float
    predicted_random: float


def compare_pose_selection(design: Design, n_poses: int, *, robots: int = 3, candidates: int = 600,
                           test_poses: int = 200, noise: float = DEFAULT_NOISE,
                           seed: int = 0) -> PoseSelectionComparison:
    """Calibrate simulated robots on ``n_poses`` D-optimal and ``n_poses`` random poses (drawn from
    the same candidates) and measure both on the same held-out poses."""
    rng = np.random.default_rng(seed)
    robot = Robot(design)
    v0 = parameter_vector(design)
    pool = candidate_joints(robot, candidates, rng)
    ident = identifiability(pool, v0)
    free = ident.free_index
    jac = tip_jacobian(pool, v0)[:, :, free] * parameter_scales()[free]
    chosen_index = select_poses(jac, n_poses, noise=noise)
    random_index = rng.choice(candidates, n_poses, replace=False)
    chosen, random = pool[chosen_index], pool[random_index]
    test = candidate_joints(robot, test_poses, rng)
    test_jac = tip_jacobian(test, v0)[:, :, free] * parameter_scales()[free]
    rank = structural_rank(design)
    errors = {"chosen": [], "random": []}
    for _ in range(robots):
        truth = simulate_as_built(design, rng)
        v_true = parameter_vector(truth)
        for key, poses in (("chosen", chosen), ("random", random)):
            fit = calibrate(design, poses, simulate_measurements(truth, poses, noise, rng),
                            noise=noise, structural_rank=rank)
            miss = tips(test, v_true) - tips(test, parameter_vector(fit.design))
            errors[key].append(float(np.sqrt(np.mean(np.sum(miss**2, axis=1)))))
    return PoseSelectionComparison(
        n_poses=n_poses, chosen_rms=np.array(errors["chosen"]), random_rms=np.array(errors["random"]),
        chosen_o1=identifiability(chosen, v0).o1, random_o1=identifiability(random, v0).o1,
        predicted_chosen=predicted_error(jac[chosen_index], test_jac, noise),
        predicted_random=predicted_error(jac[random_index], test_jac, noise))


def plot_errors(study: CalibrationStudy, ax=None):
    """Per-pose tool-tip error before, after and held-out (mm, log scale)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 3.6), layout="constrained")
    cal = study.calibration
    rows = np.arange(cal.outliers.size)
    for values, label, marker in ((cal.residual_before, "before (nominal model)", "o"),
                                  (cal.residual_after, "after (fitted poses)", "s"),
                                  (study.held_out, f"held-out ({study.folds}-fold)", "^")):
        ax.semilogy(rows, np.linalg.norm(values, axis=1) * 1e3, marker, ms=4, label=label)
    if cal.outliers.any():
        ax.semilogy(rows[cal.outliers], np.linalg.norm(cal.residual_after[cal.outliers], axis=1) * 1e3,
                    "x", color="red", ms=9, label="flagged outlier")
    ax.set(xlabel="measurement pose", ylabel="tool-tip error (mm)",
           title="Tool-tip error before and after calibration")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return ax


def plot_residual_histograms(study: CalibrationStudy, ax=None):
    """Histograms of the residual components after calibration and held-out (um)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.5, 3.6), layout="constrained")
    cal = study.calibration
    after = cal.residual_after[~cal.outliers].ravel() * 1e6
    held = study.held_out[np.isfinite(study.held_out[:, 0])].ravel() * 1e6
    bins = np.linspace(-5 * max(cal.sigma * 1e6, 1.0), 5 * max(cal.sigma * 1e6, 1.0), 31)
    ax.hist(after, bins=bins, alpha=0.6, label="after, fitted poses")
    ax.hist(held, bins=bins, histtype="step", lw=2, label="held-out")
    ax.set(xlabel="residual component (um)", ylabel="count",
           title="Residuals after calibration (x, y, z together)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return ax


__all__ = ["MEASUREMENT_COLUMNS", "CalibrationStudy", "MeasurementPlan", "PoseSelectionComparison",
           "compare_pose_selection", "measurement_csv", "plan_measurements", "plot_errors",
           "plot_residual_histograms", "run_calibration", "simulate_as_built",
           "simulate_measurements", "structural_rank"]
