"""Shared fixtures and hypothesis settings."""

from __future__ import annotations

import os

# MuJoCo picks its OpenGL backend at its first import (some test modules import it first):
# off-screen EGL on machines without a display, as hybrid5.kinematics.mjcf does.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from hybrid5.kinematics import Design, Robot

settings.register_profile(
    "hybrid5", derandomize=True, deadline=None, max_examples=200,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("hybrid5")


@pytest.fixture(scope="session", autouse=True)
def compiled_cache(tmp_path_factory):
    """One cache of compiled functions per test session (``hybrid5.kinematics.compiled``):
    each design's functions are built at most once per session, never in the user's cache."""
    previous = os.environ.get("HYBRID5_CACHE")
    os.environ["HYBRID5_CACHE"] = str(tmp_path_factory.mktemp("hybrid5-cache"))
    yield
    if previous is None:
        os.environ.pop("HYBRID5_CACHE", None)
    else:
        os.environ["HYBRID5_CACHE"] = previous


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache folder for one test (never the user's)."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("HYBRID5_CACHE", str(folder))
    monkeypatch.delenv("HYBRID5_COMPILE", raising=False)
    monkeypatch.delenv("CC", raising=False)
    return folder


@pytest.fixture(scope="session")
def design() -> Design:
    return Design.load("wu2017")


@pytest.fixture(scope="session")
def robot(design) -> Robot:
    return Robot(design)


def random_joints(design: Design, n: int, seed: int) -> np.ndarray:
    """Uniform joint vectors over the drive, swing and a full roll range (not all assemble)."""
    rng = np.random.default_rng(seed)
    lim = design.limits
    return np.column_stack([
        rng.uniform(lim.theta_min, lim.theta_max, (n, 3)),
        rng.uniform(lim.alpha_min, lim.alpha_max, n),
        rng.uniform(-np.pi, np.pi, n),
    ])


@pytest.fixture(scope="session")
def reachable_joints(robot, design) -> np.ndarray:
    """20 000 seeded joint vectors that the forward kinematics accepts."""
    q = random_joints(design, 40_000, seed=7)
    q = q[robot.joint_reachability(q).reachable]
    return q[:20_000]
