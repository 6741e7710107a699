"""The closed-form time-optimal jerk-limited rest-to-rest S-curve: hand-derived cases, the profile
itself (integration, limits, continuity), agreement with ruckig, minimality by an LP, and fuzz."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.scurve import SCurve, scurve, scurve_durations

# --- hand-derived cases ------------------------------------------------------------------------
# (distance, v_max, a_max, j_max, duration by hand, (T_j, T_c, T_v) by hand, v reached, a reached)
HAND_CASES = {
    # v_max j_max = 10 >= a_max² = 9 and d = 10 > v_max T_a = 2 (2·0.6 + 2/3 − 0.6): both limits.
    # T = d/v + v/a + a/j.
    "v and a reached": (10.0, 2.0, 3.0, 5.0, 10 / 2 + 2 / 3 + 3 / 5, (0.6, 2 / 3 - 0.6, 5 - (0.6 + 2 / 3)),
                        True, True),
    # a_max² = 4 > v_max j_max = 1, so T_j = sqrt(v/j) = 1, T_a = 2, cruise from d = 2 on.
    # T = d/v + 2 sqrt(v/j).
    "v reached, a not": (5.0, 1.0, 2.0, 1.0, 5.0 + 2.0, (1.0, 0.0, 3.0), True, False),
    # d = 10 >= 2 a³/j² = 2 but < v_max T_a(v_max) = 10·11: a reached, no cruise.
    # T = 2 (a/j + v_p/a) with v_p² /a + v_p a/j = d, i.e. T = a/j + sqrt(a²/j² + 4 d/a).
    "a reached, v not": (10.0, 10.0, 1.0, 1.0, 1.0 + math.sqrt(41.0),
                         (1.0, (math.sqrt(41.0) - 1.0) / 2 - 1.0, 0.0), False, True),
    # d = 0.1 < 2 a³/j² = 2: d = 2 j T_j³, T = 4 T_j = 2 (4 d/j)^(1/3).
    "neither": (0.1, 1.0, 1.0, 1.0, 2.0 * (0.4) ** (1 / 3), ((0.05) ** (1 / 3), 0.0, 0.0), False, False),
    # Other numbers: d = 1e-4 < 2 a³/j² = 0.0135, v_p = j T_j² = 0.017 < v: T = 2 (2e-7)^(1/3).
    "neither, small": (1e-4, 0.5, 30.0, 2000.0, 2.0 * (2e-7) ** (1 / 3), ((2.5e-8) ** (1 / 3), 0.0, 0.0),
                       False, False),
    # Exactly at the cruise threshold with a reached: d = v T_a = 1·(2·1 + 0) with v j = a²:
    # the profile just touches v_max and a_max; T = 4 T_j.
    "both thresholds": (2.0, 1.0, 1.0, 1.0, 4.0, (1.0, 0.0, 0.0), True, True),
}


@pytest.mark.parametrize("name", list(HAND_CASES))
def test_hand_cases(name):
    d, v, a, j, duration, (tj, tc, tv), v_hit, a_hit = HAND_CASES[name]
    s = scurve(d, v, a, j)
    assert s.duration == pytest.approx(duration, rel=1e-14)
    assert s.segments == pytest.approx((tj, tc, tj, tv, tj, tc, tj), rel=1e-13, abs=1e-15 * duration)
    assert sum(s.segments) == pytest.approx(s.duration, rel=1e-15)
    assert (s.v_limited, s.a_limited) == (v_hit, a_hit)
    assert s.t_accel == pytest.approx(2 * tj + tc, rel=1e-14)
    assert s.t_cruise == pytest.approx(tv, abs=1e-14 * duration)
    assert s.v_peak <= v * (1 + 1e-14)
    assert s.a_peak <= a * (1 + 1e-14)
    assert scurve_durations(d, v, a, j) == pytest.approx(duration, rel=1e-14)


def test_zero_and_negative_distance():
    z = scurve(0.0, 1.0, 2.0, 3.0)
    assert z.duration == 0.0
    assert z.segments == (0.0,) * 7
    p, v, a, j = z(np.array([-1.0, 0.0, 1.0]))
    assert not (p.any())
    assert not (v.any())
    assert not (a.any())
    assert not (j.any())
    assert len(z.sample(100.0).t) == 1
    pos, neg = scurve(3.0, 1.0, 2.0, 3.0), scurve(-3.0, 1.0, 2.0, 3.0)
    assert neg.segments == pos.segments
    assert neg.duration == pos.duration
    t = np.linspace(-0.5, pos.duration + 0.5, 501)
    for x, y in zip(pos(t), neg(t), strict=True):
        np.testing.assert_array_equal(y, -x)
    np.testing.assert_array_equal(scurve_durations([-3.0, 3.0], 1.0, 2.0, 3.0), [pos.duration] * 2)


def test_duration_continuous_and_increasing_across_the_cases():
    """T(d) has no jump at the case boundaries 2a³/j² and v T_a(v) and never decreases."""
    v, a, j = 2.0, 3.0, 5.0          # thresholds: 2a³/j² = 2.16, v T_a = 2.5333
    d = np.linspace(0.0, 4.0, 400_001)
    T = scurve_durations(d, v, a, j)
    assert (np.diff(T) >= -1e-15).all()
    assert np.abs(np.diff(T[10_000:])).max() < 1e-4     # from d = 0.1 on (at 0, T ~ d^(1/3))
    for d_star in (2 * a**3 / j**2, v * (2 * a / j + v / a - a / j)):
        lo, hi = scurve_durations([d_star * (1 - 1e-12), d_star * (1 + 1e-12)], v, a, j)
        assert hi - lo == pytest.approx(0.0, abs=1e-10)


# --- the profile -------------------------------------------------------------------------------


def _random_cases(n: int, seed: int) -> np.ndarray:
    """(n, 4) rows ``(d, v, a, j)``: d over 6 decades, each limit over 3 decades (log-uniform)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([10 ** rng.uniform(-3, 3, n), *(10 ** rng.uniform(-1.5, 1.5, (3, n)))])


PROFILE_CASES = [c[:4] for c in HAND_CASES.values()] + [tuple(r) for r in _random_cases(12, 7)]


@pytest.mark.parametrize("case", PROFILE_CASES, ids=[f"c{i}" for i in range(len(PROFILE_CASES))])
def test_profile_integrates_and_respects_limits(case):
    d, vm, am, jm = case
    s = scurve(d, vm, am, jm)
    T = s.duration
    p_end, v_end, a_end, _ = s(T)
    assert p_end == pytest.approx(d, rel=1e-12)
    # The first half, integrated forward from rest, reaches d/2 at T/2 (the second half is its
    # reflection, so this is where the closed form's durations are checked).
    p_mid, v_mid, a_mid, _ = s(T / 2)
    assert p_mid == pytest.approx(d / 2, rel=1e-12)
    assert v_mid == pytest.approx(s.v_peak, rel=1e-14)
    assert abs(a_mid) <= 1e-13 * am
    p0, v0, a0, _ = s(0.0)
    for x, scale in ((v0, vm), (a0, am), (v_end, vm), (a_end, am)):
        assert abs(x) <= 1e-12 * scale
    assert p0 == 0.0
    t = np.linspace(0.0, T, 10_000)
    p, v, a, j = s(t)
    assert np.abs(v).max() <= vm * (1 + 1e-12)
    assert np.abs(a).max() <= am * (1 + 1e-12)
    assert np.abs(j).max() <= jm * (1 + 1e-15)
    assert (np.diff(p) >= -1e-12 * d).all()      # rest to rest in one direction: no overshoot
    assert (v >= -1e-12 * vm).all()
    # Each quantity is the derivative of the one before: central differences inside the segments.
    times, _ = s.knots()
    h = 1e-5 * T
    inner = t[(np.abs(t[:, None] - times[None, :]) > 2 * h).all(axis=1)]
    pp, vp, ap, _ = s(inner + h)
    pm, vm_, am_, _ = s(inner - h)
    _, v_c, a_c, j_c = s(inner)
    np.testing.assert_allclose((pp - pm) / (2 * h), v_c, rtol=0, atol=1e-9 * vm + jm * h**2)
    np.testing.assert_allclose((vp - vm_) / (2 * h), a_c, rtol=0, atol=1e-9 * am + 1e-9 * vm / h)
    np.testing.assert_allclose((ap - am_) / (2 * h), j_c, rtol=0, atol=1e-6 * jm + 1e-9 * am / h)


@pytest.mark.parametrize("case", PROFILE_CASES, ids=[f"c{i}" for i in range(len(PROFILE_CASES))])
def test_continuity_at_the_junctions(case):
    """p, v, a have no jump at the eight segment ends nor at T/2, where the forward half meets its
    reflection: the change across ±δ is O(δ)."""
    s = scurve(*case)
    times, states = s.knots()
    delta = 1e-9 * s.duration
    at_junctions = np.append(times, s.duration / 2)
    lo, hi = s(at_junctions - delta), s(at_junctions + delta)
    _, vm, am, jm = case
    bounds = (2 * delta * vm * (1 + 1e-6) + 1e-13 * abs(case[0]), 2 * delta * am * (1 + 1e-6) + 1e-13 * vm,
              2 * delta * jm * (1 + 1e-6) + 1e-13 * am)
    for q in range(3):
        assert np.abs(hi[q] - lo[q]).max() <= bounds[q]
    # The states at the knots are the evaluated ones, and rest at both ends.
    at = s(times)
    # (the knot times carry the rounding of T: allow each quantity's rate times a few ulps of T)
    ulps = 4 * np.spacing(s.duration)
    for q, (scale, rate) in enumerate(((abs(case[0]), vm), (vm, am), (am, jm))):
        np.testing.assert_allclose(at[q], states[:, q], rtol=1e-13, atol=1e-13 * scale + rate * ulps)
    assert states[-1, 0] == pytest.approx(case[0], rel=1e-12)


def test_outside_the_motion_and_sampling():
    s = scurve(2.0, 1.0, 1.5, 4.0)
    p, v, a, j = s(np.array([-1.0, s.duration + 1.0]))
    np.testing.assert_array_equal(p, [0.0, 2.0])
    assert not (v.any())
    assert not (a.any())
    assert not (j.any())
    smp = s.sample(250.0)
    assert smp.t[0] == 0.0
    assert smp.t[-1] >= s.duration > smp.t[-2]  # t_k = k / rate, the end held
    assert np.diff(smp.t).max() <= 1 / 250 + 1e-12
    np.testing.assert_array_equal(smp.p, s(smp.t)[0])
    with pytest.raises(InvalidInputError, match="rate"):
        s.sample(0.0)
    with pytest.raises(InvalidInputError, match=r"t\[1\] = nan: times must be finite"):
        s(np.array([0.0, math.nan]))


def test_batch_equals_scalar():
    cases = _random_cases(300, 3)
    cases[::7, 0] *= -1
    batch = scurve_durations(*cases.T)
    single = [scurve(*c).duration for c in cases]
    np.testing.assert_array_equal(batch, single)
    # Broadcasting: one set of limits over a grid of distances.
    assert scurve_durations(np.ones((3, 4)), 1.0, [1.0, 2.0, 3.0, 4.0], 1.0).shape == (3, 4)


# --- validation --------------------------------------------------------------------------------


@pytest.mark.parametrize("arg", ["v_max", "a_max", "j_max"])
@pytest.mark.parametrize(("bad", "why"), [
    (math.nan, "must be finite and > 0"), (math.inf, "must be finite and > 0"),
    (-math.inf, "must be finite and > 0"), (0.0, "must be finite and > 0"),
    (-1.0, "must be finite and > 0"), (True, "not a number"), ("1", "not a number"),
    (None, "not a number"),
])
def test_bad_limits(arg, bad, why):
    kwargs = {"distance": 1.0, "v_max": 1.0, "a_max": 1.0, "j_max": 1.0, arg: bad}
    with pytest.raises(InvalidInputError, match=f"{arg} = {re.escape(repr(bad))}: {why}"):
        scurve(**kwargs)
    if not isinstance(bad, str | bool) and bad is not None:
        with pytest.raises(InvalidInputError, match=rf"{arg}\[1\] = .*: must be finite and > 0"):
            scurve_durations(*{**kwargs, arg: [1.0, bad]}.values())


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, None, "2"])
def test_bad_distance(bad):
    with pytest.raises(InvalidInputError, match=f"distance = {re.escape(repr(bad))}"):
        scurve(bad, 1.0, 1.0, 1.0)
    if isinstance(bad, float):
        msg = rf"distances\[0, 1\] = {re.escape(repr(bad))}: must be finite"
        with pytest.raises(InvalidInputError, match=msg):
            scurve_durations([[1.0, bad]], 1.0, 1.0, 1.0)


def test_invalid_input_is_a_value_error():
    with pytest.raises(ValueError, match="j_max"):
        scurve(1.0, 1.0, 1.0, -2.0)
    assert isinstance(scurve(1.0, 1.0, 1.0, 1.0), SCurve)


# --- against ruckig ----------------------------------------------------------------------------

RUCKIG_CASES = 4000


def test_against_ruckig():
    """ruckig (Berscheid & Kröger 2021) is time-optimal for one DOF from rest to rest."""
    ruckig = pytest.importorskip("ruckig", reason="ruckig is not installed (pip install ruckig)")
    cases = _random_cases(RUCKIG_CASES, 2024)
    cases[1::2, 0] *= -1                       # half of them backwards
    ours = scurve_durations(*cases.T)
    otg, traj, inp = ruckig.Ruckig(1), ruckig.Trajectory(1), ruckig.InputParameter(1)
    theirs = np.empty(len(cases))
    for i, (d, v, a, j) in enumerate(cases):
        inp.current_position, inp.target_position = [0.0], [float(d)]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [float(v)], [float(a)], [float(j)]
        assert otg.calculate(inp, traj) == ruckig.Result.Working
        theirs[i] = traj.duration
    rel = np.abs(ours - theirs) / theirs
    assert rel.max() < 1e-6, f"worst relative difference {rel.max():.3e} at case {cases[np.argmax(rel)]}"
    # The random set covers the four cases.
    kinds = {(s.v_limited, s.a_limited) for s in (scurve(*c) for c in cases[:400])}
    assert kinds == {(True, True), (True, False), (False, True), (False, False)}


# --- minimality: no shorter duration admits a feasible profile ---------------------------------


def _lp_feasible(T: float, d: float, vm: float, am: float, jm: float, n: int) -> bool:
    """Whether a piecewise-constant jerk on ``n`` equal steps over ``T`` moves ``d`` from rest to
    rest with |j| <= jm, |a| <= am at the nodes (exact: a is piecewise linear) and |v| <= vm at
    the nodes. Exact integration steps; variables (p, v, a) at the nodes and the jerks."""
    h, m = T / n, n + 1
    P, V, A, U = 0, m, 2 * m, 3 * m
    k = np.arange(n)
    entries = [  # (row block, column offset, coefficient)
        (0, A + 1, 1.0), (0, A, -1.0), (0, U, -h),
        (1, V + 1, 1.0), (1, V, -1.0), (1, A, -h), (1, U, -h * h / 2),
        (2, P + 1, 1.0), (2, P, -1.0), (2, V, -h), (2, A, -h * h / 2), (2, U, -h**3 / 6),
    ]
    rows = np.concatenate([blk * n + k for blk, _, _ in entries])
    cols = np.concatenate([col + k for _, col, _ in entries])
    vals = np.concatenate([np.full(n, c) for _, _, c in entries])
    a_eq = sp.csr_matrix((vals, (rows, cols)), shape=(3 * n, 3 * m + n))
    ub = np.concatenate([np.full(m, np.inf), np.full(m, vm), np.full(m, am), np.full(n, jm)])
    lb = -ub
    for idx, val in ((P, 0.0), (P + n, d), (V, 0.0), (V + n, 0.0), (A, 0.0), (A + n, 0.0)):
        lb[idx] = ub[idx] = val
    res = linprog(np.zeros(3 * m + n), A_eq=a_eq, b_eq=np.zeros(3 * n),
                  bounds=np.column_stack([lb, ub]), method="highs")
    assert res.status in (0, 2), res.message   # feasible or infeasible, nothing else
    return res.status == 0


@pytest.mark.parametrize("name", ["v and a reached", "v reached, a not", "a reached, v not", "neither"])
def test_minimal_by_lp(name):
    """Bisection on T of the LP: the shortest feasible T agrees with the closed form to 1e-3, and
    T (1 - 1e-3) is infeasible."""
    d, vm, am, jm = HAND_CASES[name][:4]
    T = scurve(d, vm, am, jm).duration
    n = 400
    assert not _lp_feasible(T * (1 - 1e-3), d, vm, am, jm, n)
    lo, hi = 0.9 * T, 1.1 * T
    assert not _lp_feasible(lo, d, vm, am, jm, n)
    assert _lp_feasible(hi, d, vm, am, jm, n)
    while hi - lo > 1e-4 * T:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _lp_feasible(mid, d, vm, am, jm, n) else (mid, hi)
    assert abs(hi / T - 1) < 1e-3


# --- fuzz --------------------------------------------------------------------------------------

_pos = st.floats(min_value=1e-4, max_value=1e4, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(d=st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False),
       v=_pos, a=_pos, j=_pos)
def test_fuzz(d, v, a, j):
    s = scurve(d, v, a, j)
    assert math.isfinite(s.duration)
    assert s.duration >= 0.0
    assert all(math.isfinite(x) and x >= 0.0 for x in s.segments)
    assert s.duration == scurve_durations(d, v, a, j)
    p, vel, acc, _jerk = s(np.linspace(0.0, s.duration, 64))
    assert np.isfinite(p).all()
    assert np.isfinite(vel).all()
    assert np.isfinite(acc).all()
    assert p[-1] == pytest.approx(d, rel=1e-9, abs=1e-300)
    assert np.abs(vel).max() <= v * (1 + 1e-9)
    assert np.abs(acc).max() <= a * (1 + 1e-9)
