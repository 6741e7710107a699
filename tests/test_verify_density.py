"""The check between gridpoints of a TOPP profile (optim/verify.py): the sampling rule (ends and
midpoint of every interval, step <= L / VERIFY_PATH_SAMPLES, suspect intervals resampled) finds
torque excesses confined to the inside of one interval, on a coarse and a fine grid."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.paths import JointPath, standard_cycle
from hybrid5.optim.topp import TOPP_TOL, make_grid, topp
from hybrid5.optim.verify import (
    VERIFY_PATH_SAMPLES,
    path_sample_counts,
    sample_grid,
    suspect_intervals,
    verify_parameterization,
)


@pytest.fixture(scope="module")
def model():
    design = Design.load("wu2017")
    robot = Robot(design)
    return design, JointPath(robot, standard_cycle()), Dynamics(robot), \
        MotionLimits.from_design(design)


@pytest.fixture(scope="module", params=[50, 1000], ids=["coarse", "fine"])
def solved(request, model):
    _design, jp, dyn, limits = model
    res = topp(jp, limits, dynamics=dyn, gridpoints=make_grid(jp, request.param), refine=False,
               warn=False)
    return res


class BumpedDynamics:
    """The true inverse dynamics with a torque excess on one joint around ``q_star``: the ratio
    ``|tau| / limit`` raised to at least ``1 + height (2 hat - 1)`` where the hat
    ``1 - |q - q*| / radius`` exceeds 1/2, i.e. above the limit within ``radius / 2`` of ``q*``
    and above ``1 + tol`` within ``radius (1 - tol / height) / 2``."""

    def __init__(self, dyn, q_star, radius, height, joint, limit):
        self.dyn, self.q_star, self.radius = dyn, q_star, radius
        self.height, self.joint, self.limit = height, joint, limit

    def inverse_dynamics(self, q, qd, qdd):
        tau = np.array(self.dyn.inverse_dynamics(q, qd, qdd))
        hat = 1.0 - np.linalg.norm(q - self.q_star, axis=1) / self.radius
        j = self.joint
        raised = np.maximum(np.abs(tau[:, j]), self.limit * (1.0 + self.height * (2 * hat - 1)))
        tau[:, j] = np.where(hat > 0.5, np.sign(tau[:, j]) * raised, tau[:, j])
        return tau


def _bump_at(model, res, frac, height):
    """A bump at ``frac`` of the interval (not already failing) closest to a torque limit, on
    that joint, above the limit over 1.5 first-pass sample steps of s; above ``1 + TOPP_TOL``
    over 1.2 steps for ``height = 5 TOPP_TOL`` (so some sample always falls there)."""
    design, jp, dyn, _limits = model
    ver = res.verification
    ratio = np.where([b.startswith("joint torque") for b in ver.binding], ver.binding_ratio, 0.0)
    ratio[ver.bad_intervals] = 0.0
    ratio[[0, -1]] = 0.0  # not at the path's ends
    i = int(np.argmax(ratio))
    name = ver.binding[i]
    joint = ["theta1", "theta2", "theta3", "alpha", "beta"].index(name.split()[-1])
    delta = res.s[i + 1] - res.s[i]
    step = delta / (path_sample_counts(res.s)[i] - 1)
    s_star = res.s[i] + frac * delta
    q_star, dq_star, _ = jp.evaluate(np.array([s_star]))
    half = 1.5 * step  # the hat's half-width in s
    assert res.s[i] < s_star - half / 2
    assert s_star + half / 2 < res.s[i + 1]
    radius = half * float(np.linalg.norm(dq_star[0]))  # |q(s) - q*| ~ |q'| |s - s*| locally
    bumped = BumpedDynamics(dyn, q_star[0], radius, height, joint,
                            float(design.drives.peak_torque[joint]))
    return bumped, i, name


@pytest.mark.parametrize("frac", [0.41, 0.5, 0.59])
def test_an_excess_inside_one_interval_is_found(model, solved, frac):
    _design, jp, _dyn, limits = model
    res = solved
    n = res.s.shape[0] - 1
    counts = path_sample_counts(res.s)
    fracs = [frac] if n > 100 else [frac - 0.3, frac, frac + 0.3]  # coarse: anywhere inside
    for f in fracs:
        # above the limit by 5 tol at the peak: the part above 1 + tol is ~1.3 sample steps wide
        bumped, i, name = _bump_at(model, res, f, 5 * TOPP_TOL)
        ver = verify_parameterization(jp, res.s, res.sd**2, limits, bumped, tol=TOPP_TOL)
        assert not ver.passed
        assert ver.binding[i] == name
        assert ver.binding_ratio[i] > 1.0 + 2 * TOPP_TOL
        assert i not in res.verification.bad_intervals
        assert set(ver.bad_intervals.tolist()) == set(res.verification.bad_intervals) | {i}
        assert ver.samples >= counts.sum()
        # the same bump below the tolerance passes: the check is not just failing everywhere
        small, *_ = _bump_at(model, res, f, 0.3 * TOPP_TOL)
        again = verify_parameterization(jp, res.s, res.sd**2, limits, small, tol=TOPP_TOL)
        assert np.array_equal(again.bad_intervals, res.verification.bad_intervals)


def test_the_coarse_grid_is_sampled_finer_than_ten_per_interval(model):
    """On 50 gridpoints the step L/1500 finds a bump the former 11 samples per interval miss."""
    _design, jp, dyn, limits = model
    res = topp(jp, limits, dynamics=dyn, gridpoints=make_grid(jp, 50), refine=False, warn=False)
    counts = path_sample_counts(res.s)
    assert (counts - 1).sum() >= VERIFY_PATH_SAMPLES
    assert np.all(np.diff(res.s) / (counts - 1) <= jp.length / VERIFY_PATH_SAMPLES * (1 + 1e-9))
    # a bump between two of the former samples (at 0.05 of the interval from the 10 % marks)
    bumped, i, *_ = _bump_at(model, res, 0.15, 5 * TOPP_TOL)
    former = verify_parameterization(jp, res.s, res.sd**2, limits, bumped, density=11,
                                     path_samples=0, resample=1, tol=TOPP_TOL)
    assert i not in former.bad_intervals
    now = verify_parameterization(jp, res.s, res.sd**2, limits, bumped, tol=TOPP_TOL)
    assert i in now.bad_intervals


def test_suspect_intervals_flag_curvature_that_can_hide_an_excess():
    interval = np.repeat(np.arange(4), 3)
    ratios = np.array([[0.99], [0.999], [0.99],   # on the limit, curved: could hide an excess
                       [0.50], [0.60], [0.50],    # far from the limit
                       [1.0], [1.0], [1.0],       # flat on the limit
                       [0.9], [0.9995], [0.9]])   # at the midpoint, peaked
    assert suspect_intervals(ratios, interval, 1e-3).tolist() == [0, 3]
    assert suspect_intervals(ratios[:, :0], interval, 1e-3).size == 0


@pytest.mark.parametrize("second_pass", [False, True])
def test_the_check_equals_a_direct_recomputation(model, solved, second_pass):
    """Shared path evaluations (one per distinct point, left-sided at breakpoints) give the same
    ratios as evaluating every sample on its own side with JointPath.motion; with a tolerance
    of -1 every interval is suspect, and the second pass samples each 10x more finely."""
    design, jp, dyn, limits = model
    res = solved
    counts = path_sample_counts(res.s)
    if second_pass:
        ver = verify_parameterization(jp, res.s, res.sd**2, limits, dyn, tol=-1.0)
        counts = 10 * (counts - 1) + 1
    else:
        ver = verify_parameterization(jp, res.s, res.sd**2, limits, dyn, resample=1,
                                      tol=TOPP_TOL)
    assert ver.samples == counts.sum()
    s, interval, right_end = sample_grid(res.s, counts)
    x = res.sd[interval] ** 2 + 2.0 * res.sdd[interval] * (s - res.s[interval])
    x[right_end] = res.sd[interval[right_end] + 1] ** 2
    tau = np.empty((s.shape[0], 5))
    for side, sel in (("right", ~right_end), ("left", right_end)):
        q, qd, qdd = jp.motion(s[sel], np.sqrt(np.maximum(x[sel], 0.0)), res.sdd[interval[sel]],
                               side=side)
        tau[sel] = dyn.inverse_dynamics(q, qd, qdd)
    ratio = np.abs(tau) / design.drives.peak_torque
    for j, name in enumerate(["theta1", "theta2", "theta3", "alpha", "beta"]):
        check = next(c for c in ver.checks if c.name == f"joint torque {name}")
        assert check.ratio == pytest.approx(ratio[:, j].max(), rel=1e-12, abs=1e-12)


def test_the_check_finds_the_worst_excess_of_a_dense_check(model, solved):
    """The worst ratio of each limit is at most 2e-5 below that of 41 samples per interval."""
    _design, jp, dyn, limits = model
    res = solved
    dense = verify_parameterization(jp, res.s, res.sd**2, limits, dyn, density=41,
                                    path_samples=0, resample=1, tol=TOPP_TOL)
    ours = res.verification
    if res.s.shape[0] > 500:
        assert ours.samples < dense.samples / 10  # the fine grid: ends and midpoints only
    for a, b in zip(ours.checks, dense.checks, strict=True):
        assert a.name == b.name
        assert a.ratio >= b.ratio - 2e-5
