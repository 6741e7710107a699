"""``hybrid5 codegen``: the generated C builds with ``cc -O2 -shared -fPIC`` (through its
Makefile) and its six functions agree with the toolkit on 10^4 states to 1e-12."""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid5.kinematics import Design, Reason, codegen
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.studies.cli import app

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no system C compiler 'cc' on PATH: the "
                                                 "generated C cannot be built here")
N_STATES = 10_000
DOUBLE5 = ctypes.c_double * 5


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """The generated C of wu2017, built by its Makefile (or the same command without make)."""
    if CC is None:
        pytest.skip("no system C compiler 'cc' on PATH: the generated C cannot be built here")
    out = tmp_path_factory.mktemp("codegen") / "wu2017"
    codegen.export(Design.load("wu2017"), out)
    makefile = (out / "Makefile").read_text()
    assert "-shared -fPIC" in makefile
    assert "CFLAGS ?= -O2" in makefile
    if shutil.which("make"):
        subprocess.run(["make", "-C", str(out)], check=True, capture_output=True)
    else:
        subprocess.run([CC, "-O2", "-shared", "-fPIC", "-o", str(out / "libhybrid5.so"),
                        str(out / "hybrid5.c"), "-lm"], check=True, capture_output=True)
    lib = ctypes.CDLL(str(out / "libhybrid5.so"))
    for name in codegen.FUNCTIONS:
        getattr(lib, name).restype = ctypes.c_int
    return lib


def call(fn, *rows, width=5):
    """Call a C function on each row; returns (outputs (N, width), status (N,))."""
    n = rows[0].shape[0]
    out = np.empty((n, width))
    status = np.empty(n, dtype=int)
    buffer = (ctypes.c_double * width)()
    for i in range(n):
        status[i] = fn(*(DOUBLE5(*r[i]) for r in rows), buffer)
        out[i] = buffer[:]
    return out, status


@pytest.fixture(scope="module")
def states(reachable_joints):
    rng = np.random.default_rng(3)
    q = reachable_joints[:N_STATES]
    return q, rng.normal(0.0, 2.0, q.shape), rng.normal(0.0, 20.0, q.shape)


@needs_cc
def test_kinematics_agree_with_numpy(library, robot, states):
    q = states[0]
    poses = robot.fk(q)
    ik, status = call(library.ik, poses)
    assert (status == 0).all()
    assert np.abs(ik - robot.ik(poses)).max() < 1e-12
    fk, status = call(library.fk, q)
    assert (status == 0).all()
    assert np.abs(fk - poses).max() < 1e-12
    jac, _ = call(library.jacobian, q, width=25)
    assert np.abs(jac.reshape(-1, 5, 5) - robot.tool_jacobian(q)).max() < 1e-12


@needs_cc
def test_dynamics_agree_with_the_toolkit(library, robot, states):
    q, qd, qdd = states
    dyn = Dynamics(robot, jit=False)  # the interpreted CasADi graph, not a compiled copy
    tau, _ = call(library.inverse_dynamics, q, qd, qdd)
    reference = dyn.inverse_dynamics(q, qd, qdd)
    assert np.abs(tau - reference).max() < 1e-12 * max(1.0, np.abs(reference).max())
    mass, _ = call(library.mass_matrix, q[:2000], width=25)
    assert np.abs(mass.reshape(-1, 5, 5) - dyn.mass_matrix(q[:2000])).max() < 1e-12
    grav, _ = call(library.gravity, q[:2000])
    assert np.abs(grav - dyn.gravity_torques(q[:2000])).max() < 1e-12


@needs_cc
def test_ik_status_names_arm_and_reason(library, robot):
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(-0.6, 0.6, (3000, 2)), rng.uniform(-1.3, -0.3, 3000),
                             rng.uniform(-2.0, 2.0, 3000), rng.uniform(-np.pi, np.pi, 3000)])
    verdict = robot.reachability(poses)
    assert 0.2 < verdict.reachable.mean() < 0.9  # both kinds are exercised
    _, status = call(library.ik, poses)
    np.testing.assert_array_equal(status == 0, verdict.reachable)
    np.testing.assert_array_equal(status % 10, verdict.reason)
    np.testing.assert_array_equal(status // 10, verdict.arm)
    assert set(np.unique(verdict.reason)) >= {Reason.OK, Reason.ASSEMBLY}


def test_header_documents_units_layout_and_names(tmp_path, design):
    files = codegen.sources(design)
    header = files["hybrid5.h"]
    for name, signature in (("ik", "int ik(const double pose[5], double q[5]);"),
                            ("jacobian", "int jacobian(const double q[5], double J[25]);")):
        assert signature in header, name
    for needle in ("row-major", "rad", "N*m", design.digest, "10 * arm + reason"):
        assert needle in header
    assert Design.from_toml(files["design.toml"], source="test").digest == design.digest


def test_cli_writes_a_fresh_folder_and_refuses_to_overwrite(tmp_path):
    runner = CliRunner()
    out = tmp_path / "c"
    result = runner.invoke(app, ["codegen", "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["Makefile", "design.toml", "hybrid5.c",
                                                     "hybrid5.h"]
    (out / "hybrid5.c").write_text("stale")
    again = runner.invoke(app, ["codegen", "--out", str(out)])
    assert again.exit_code == 2
    assert "--force" in again.output
    assert (out / "hybrid5.c").read_text() == "stale"  # nothing touched
    forced = runner.invoke(app, ["codegen", "--out", str(out), "--force"])
    assert forced.exit_code == 0
    assert "int ik(" in (out / "hybrid5.c").read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["c"]  # no temporary folder left


@pytest.mark.parametrize("args", [["--out", "{tmp}/missing/c"], ["--out", "{tmp}/file"],
                                  ["--out", "{tmp}/c", "--design", "nosuch"]])
def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, args):
    (tmp_path / "file").write_text("x")
    args = [a.format(tmp=tmp_path) for a in args]
    result = CliRunner().invoke(app, ["codegen", *args])
    assert result.exit_code == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
