"""The project-wide solver status set: mappings, grouping, warnings and errors."""

from __future__ import annotations

import pytest

from hybrid5.kinematics.errors import Hybrid5Error
from hybrid5.optim.status import (
    InaccurateSolutionWarning,
    InfeasibleError,
    SolverError,
    SolveResult,
    SolveStats,
    Status,
    check_status,
    from_cvxpy,
    from_ipopt,
    from_toppra,
)


def test_success_group_is_exactly_optimal_and_inaccurate():
    assert {s for s in Status if s.is_success} == {Status.OPTIMAL, Status.OPTIMAL_INACCURATE}


@pytest.mark.parametrize(("native", "expected"), [
    ("optimal", Status.OPTIMAL), ("optimal_inaccurate", Status.OPTIMAL_INACCURATE),
    ("infeasible", Status.INFEASIBLE), ("infeasible_inaccurate", Status.INFEASIBLE),
    ("unbounded", Status.UNBOUNDED), ("user_limit", Status.ITERATION_LIMIT),
    ("solver_error", Status.NUMERICAL_ERROR), ("something new", Status.ERROR), (None, Status.ERROR),
])
def test_cvxpy_mapping(native, expected):
    assert from_cvxpy(native) is expected


def test_cvxpy_mapping_covers_every_cvxpy_status():
    import cvxpy.settings as s

    for name in (s.OPTIMAL, s.OPTIMAL_INACCURATE, s.INFEASIBLE, s.INFEASIBLE_INACCURATE,
                 s.UNBOUNDED, s.UNBOUNDED_INACCURATE, s.USER_LIMIT, s.SOLVER_ERROR):
        assert from_cvxpy(name) is not Status.ERROR, name


@pytest.mark.parametrize(("native", "expected"), [
    ("Solve_Succeeded", Status.OPTIMAL), ("Solved_To_Acceptable_Level", Status.OPTIMAL_INACCURATE),
    ("Infeasible_Problem_Detected", Status.INFEASIBLE),
    ("Maximum_Iterations_Exceeded", Status.ITERATION_LIMIT),
    ("Restoration_Failed", Status.NUMERICAL_ERROR), ("Invalid_Option", Status.ERROR),
    ("not an ipopt code", Status.ERROR),
])
def test_ipopt_mapping(native, expected):
    assert from_ipopt(native) is expected


def test_toppra_mapping_covers_every_return_code():
    from toppra.algorithm import ParameterizationReturnCode as Code

    expected = {Code.Ok: Status.OPTIMAL, Code.FailUncontrollable: Status.INFEASIBLE,
                Code.ErrForwardPassFail: Status.NUMERICAL_ERROR, Code.ErrShortPath: Status.ERROR,
                Code.ErrUnknown: Status.ERROR}
    assert set(expected) == set(Code)
    for code, status in expected.items():
        assert from_toppra(code) is status
        assert from_toppra(code.name) is status


def test_check_status_warns_raises_or_passes():
    check_status(Status.OPTIMAL, "fine")
    with pytest.warns(InaccurateSolutionWarning, match="loose"):
        check_status(Status.OPTIMAL_INACCURATE, "loose")
    with pytest.raises(InfeasibleError, match="no way") as info:
        check_status(Status.INFEASIBLE, "no way")
    assert info.value.status is Status.INFEASIBLE
    for status in (Status.ITERATION_LIMIT, Status.NUMERICAL_ERROR, Status.ERROR, Status.UNBOUNDED):
        with pytest.raises(SolverError) as info:
            check_status(status, "broken")
        assert info.value.status is status
        assert not isinstance(info.value, InfeasibleError)


def test_errors_derive_from_the_toolkit_base():
    err = InfeasibleError("x", where=0.1, which="joint torque theta1", index=3)
    assert isinstance(err, SolverError)
    assert isinstance(err, Hybrid5Error)
    assert (err.where, err.which, err.index) == (0.1, "joint torque theta1", 3)


def test_result_success_follows_status_and_stats_time_phases():
    stats = SolveStats(solver="x")
    with stats.timer("a"):
        pass
    with stats.timer("a"):
        pass
    assert set(stats.times) == {"a"}
    assert stats.total_time == pytest.approx(stats.times["a"])
    assert SolveResult(Status.OPTIMAL_INACCURATE, "", stats).success
    assert not SolveResult(Status.NUMERICAL_ERROR, "", stats).success
