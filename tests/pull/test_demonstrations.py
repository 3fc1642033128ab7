"""Glove-driven trials on the simulated TWENDY-ONE: an intentional failure drops the sphere, a
nominal pull succeeds, every step is kept, and a trial set round trips through its .npz."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsdk.interfaces.errors import ConfigurationError
from handsdk.pull.demonstrations import drop_step, load_trials, operator_goal, run_trial, save_trials
from handsdk.pull.tasks import task_postures
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import regrasp_rig


def test_drop_step_is_where_the_sphere_starts_its_fall_for_good() -> None:
    assert drop_step(np.array([0.2, 0.2, 0.17, 0.2, 0.15, 0.1])) == 4
    assert drop_step(np.array([0.2, 0.17, 0.195])) == -1  # caught again
    assert drop_step(np.array([0.2, 0.19, 0.185])) == -1  # sagged, not fallen


def test_operator_goals_by_mode() -> None:
    p = task_postures("pull", 0.035)
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(operator_goal("nominal", p, rng), p.goal)
    assert np.all(operator_goal("open", p, rng) <= p.start)
    with pytest.raises(ConfigurationError, match="mode"):
        operator_goal("wild", p, rng)
    with pytest.raises(ConfigurationError, match="task"):
        task_postures("twist", 0.035)


def test_trials_on_the_sim_are_judged_and_round_trip(tmp_path: Path) -> None:
    with regrasp_rig(ObjectConfig(shape="sphere", size=0.035, mass=0.02)) as rig:
        opened = run_trial(rig, "pull", 0.035, (0.0, 0.0, 0.0), "open", seed=3)
        pulled = run_trial(rig, "pull", 0.035, (0.0, 0.0, 0.0), "nominal", seed=4)
    assert not opened.info.success and 0 <= opened.info.drop_step < len(opened.motors)
    assert not opened.held[-1] and opened.held[0]
    assert pulled.info.success and pulled.info.drop_step == -1
    assert pulled.object[0, 0] - pulled.object[-1, 0] >= 0.012  # towards the palm
    assert pulled.motors.shape == (len(pulled.touch), 7) and pulled.touch.shape[1] == 14
    assert np.abs(pulled.touch[len(pulled.touch) // 2, :12]).max() > 0.1  # the F/T feel the grasp
    save_trials(tmp_path / "set.npz", [opened, pulled])
    back = load_trials(tmp_path / "set.npz")
    assert [t.info for t in back] == [opened.info, pulled.info]
    np.testing.assert_array_equal(back[1].touch, pulled.touch)
    with pytest.raises(ConfigurationError, match="no trials"):
        save_trials(tmp_path / "none.npz", [])
