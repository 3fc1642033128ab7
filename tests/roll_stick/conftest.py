"""Shared fixtures: one compiled stick scene and its filtered action set per test session."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from handsdk.roll_stick.actions import ActionSet, filter_actions
from handsdk.roll_stick.data import Transitions
from handsdk.roll_stick.model import DynamicsEnsemble, TrainConfig, train
from handsdk.roll_stick.scene import RollScene


@pytest.fixture(scope="session")
def stick_scene() -> RollScene:
    return RollScene("stick", seed=0)


@pytest.fixture(scope="session")
def action_set(stick_scene: RollScene) -> ActionSet:
    return filter_actions(stick_scene)


def synthetic(n: int, seed: int = 0) -> Transitions:
    """y moves by 20 mm per rad of the first action joint; s is 1.5 unless the second joint is high."""
    rng = np.random.default_rng(seed)
    action = rng.uniform(-0.5, 0.5, (n, 7))
    tactile = np.column_stack([rng.uniform(1.2, 2.0, n), rng.normal(0, 0.5, n), rng.uniform(-5, 5, n),
                               rng.uniform(-0.3, 0.3, n)])
    success = action[:, 1] < 0.35
    nxt = tactile.copy()
    nxt[:, 0] = np.where(success, 1.5, 0.5) + rng.normal(0, 0.02, n)
    nxt[:, 2] = tactile[:, 2] + 20.0 * action[:, 0] + rng.normal(0, 0.05, n)
    nxt[~success, 1:] = 0.0
    angles = rng.normal(0, 0.3, (n, 8))
    return Transitions(tactile, angles, rng.normal(0, 0.1, (n, 8)), action, nxt, angles, angles * 0, success)


@pytest.fixture(scope="session")
def trained() -> tuple[DynamicsEnsemble, Transitions]:
    data = synthetic(600)
    return train(data, torques=False, config=TrainConfig(epochs=60, batch=64, lr=3e-3), members=4), synthetic(200, 1)


