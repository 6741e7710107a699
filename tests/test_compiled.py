"""The disk cache of compiled CasADi functions: keyed by design, broken entries rebuilt, and
the uncompiled code used without a compiler or with ``HYBRID5_COMPILE=0``."""

from __future__ import annotations

import pickle
import shutil
import warnings

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot, compiled
from hybrid5.kinematics.dynamics import Dynamics

needs_cc = pytest.mark.skipif(shutil.which("cc") is None,
                              reason="no system C compiler 'cc' on PATH: nothing to compile")


def libraries(folder):
    return sorted(p.name for p in folder.glob("*.so"))


def test_cache_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("HYBRID5_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert compiled.cache_dir() == tmp_path / "hybrid5"
    monkeypatch.setenv("HYBRID5_CACHE", str(tmp_path / "mine"))
    assert compiled.cache_dir() == tmp_path / "mine"


@needs_cc
def test_compiled_ik_equals_the_interpreted_function(cache, robot, reachable_joints):
    poses = robot.fk(reachable_joints[:5000])
    fn = compiled.load(robot.symbolic.ik, robot.design.digest)
    assert fn is not None
    assert libraries(cache) == [fn.library.name]
    (q,) = fn(poses)
    reference = np.asarray(robot.symbolic.ik.map(len(poses))(poses.T)).T
    assert np.abs(q - reference).max() < 1e-13
    np.testing.assert_array_equal(fn(poses[0])[0], q[:1])  # one (5,) row


@needs_cc
def test_key_changes_with_the_design(cache, design):
    other = design.with_geometry(L2=design.geometry.L2 + 0.01)
    assert other.digest != design.digest
    a = compiled.load(Robot(design).symbolic.ik, design.digest)
    b = compiled.load(Robot(other).symbolic.ik, other.digest)
    assert a.library != b.library
    assert len(libraries(cache)) == 2
    again = compiled.load(Robot(design).symbolic.ik, design.digest, build=False)
    assert again is not None
    assert again.library == a.library


@needs_cc
@pytest.mark.parametrize("damage", ["garbage", "checksum", "record"])
def test_a_broken_entry_is_rebuilt(cache, robot, damage):
    fn = compiled.load(robot.symbolic.ik, robot.design.digest)
    record = fn.library.with_suffix(".json")
    if damage == "garbage":  # a new file: the loaded library must stay mapped as it was
        fn.library.unlink()
        fn.library.write_bytes(b"not a shared library")
    elif damage == "checksum":
        record.write_text(record.read_text().replace('"sha256": "', '"sha256": "0'))
    else:
        record.unlink()
    assert compiled.load(robot.symbolic.ik, robot.design.digest, build=False) is None
    rebuilt = compiled.load(robot.symbolic.ik, robot.design.digest)
    assert rebuilt is not None
    assert record.exists()
    pose = robot.fk(np.array([0.1, 0.2, 0.3, 0.1, 0.0]))
    np.testing.assert_allclose(rebuilt(pose)[0][0], robot.ik(pose), atol=1e-13)


def test_without_a_compiler_the_uncompiled_code_runs(cache, monkeypatch, robot):
    monkeypatch.setenv("CC", str(cache / "no-such-compiler"))
    monkeypatch.setattr(compiled, "_warned", set())
    with pytest.warns(RuntimeWarning, match="no C compiler found"):
        assert compiled.load(robot.symbolic.ik, robot.design.digest) is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once only
        assert compiled.load(robot.symbolic.ik, robot.design.digest) is None
        dyn = Dynamics(robot)
        q = robot.ik(np.array([0.05, 0.0, -0.9, 0.2, 0.1]))
        tau = dyn.inverse_dynamics(q, np.ones(5), np.ones(5))
    reference = Dynamics(robot, jit=False).inverse_dynamics(q, np.ones(5), np.ones(5))
    np.testing.assert_allclose(tau, reference, rtol=1e-12, atol=1e-12)
    assert not cache.exists()


def test_compile_zero_disables(cache, monkeypatch, robot):
    monkeypatch.setenv("HYBRID5_COMPILE", "0")
    assert compiled.load(robot.symbolic.ik, robot.design.digest) is None
    hot = compiled.HotFunction(robot.symbolic.ik, robot.design.digest,
                               lambda rows: ["fallback"])
    assert hot(np.zeros((3, 5))) == ["fallback"]
    assert hot.compiled is None
    assert not cache.exists()


@needs_cc
def test_hot_function_builds_once_worth_it_and_takes_a_cached_entry(cache, robot,
                                                                    reachable_joints):
    calls = []

    def fallback(rows):
        calls.append(rows.shape[0])
        return [np.asarray(robot.symbolic.ik.map(rows.shape[0])(rows.T)).T]

    poses = robot.fk(reachable_joints[:600])
    hot = compiled.HotFunction(robot.symbolic.ik, robot.design.digest, fallback,
                               build_after=1000)
    first = hot(poses)
    hot(poses)
    assert calls == [600, 600]
    assert hot.compiled is None
    assert not cache.exists()
    third = hot(poses)  # 1200 rows seen: built now
    assert calls == [600, 600]
    assert hot.compiled is not None
    np.testing.assert_allclose(third[0], first[0], atol=1e-13)
    later = compiled.HotFunction(robot.symbolic.ik, robot.design.digest, fallback,
                                 build_after=10**9)
    later(poses[:5])  # another process: the cached entry is used at once
    assert calls == [600, 600]
    assert later.compiled is not None


def test_dynamics_torques_do_not_depend_on_compilation(robot):
    """Dynamics through the session's cache (or the JIT without a compiler) equals the
    interpreted graph."""
    rng = np.random.default_rng(5)
    q = robot.ik(np.column_stack([rng.uniform(-0.1, 0.1, (50, 2)), rng.uniform(-0.95, -0.85, 50),
                                  rng.uniform(-0.5, 0.5, (50, 2))]))
    qd, qdd = rng.normal(size=(50, 5)), rng.normal(size=(50, 5))
    dyn = Dynamics(robot)
    fast = dyn.inverse_dynamics(q, qd, qdd)
    slow = Dynamics(robot, jit=False).inverse_dynamics(q, qd, qdd)
    assert np.abs(fast - slow).max() < 1e-12 * max(1.0, np.abs(slow).max())
    # a used Dynamics still pickles (to a worker process): the library is looked up again there
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(dyn)).inverse_dynamics(q, qd, qdd),
                                  fast)


def test_design_digest_is_a_sha256(design):
    assert len(design.digest) == 64
    assert design.digest == Design.load("wu2017").digest
