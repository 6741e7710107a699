"""Helpers shared by several test modules (``tests/`` is on the path, see pyproject.toml)."""

from __future__ import annotations

import numpy as np


def random_states(robot, n: int, seed: int):
    """``n`` seeded reachable joints with random rates and accelerations (rad, rad/s, rad/s²)."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack([
        rng.uniform(-0.25, 0.25, 4 * n), rng.uniform(-0.25, 0.25, 4 * n),
        rng.uniform(-1.05, -0.75, 4 * n), rng.uniform(-1.5, 1.5, 4 * n),
        rng.uniform(-np.pi, np.pi, 4 * n)])
    q = robot.ik(poses)
    q = q[~np.isnan(q).any(axis=1)][:n]
    assert q.shape == (n, 5)
    return q, rng.normal(0, 2.0, (n, 5)), rng.normal(0, 20.0, (n, 5))
