"""The pinch tasks: placing by ground truth, judging from it, and every measured value kept."""

from __future__ import annotations

import json

import numpy as np
import pytest

from handsdk.backends import RigResources
from handsdk.config import parse_rig_config, seed_rig_config
from handsdk.hands.allegro import INDEX, THUMB
from handsdk.interfaces import ConfigurationError, JointTarget
from handsdk.rig import Rig
from handsdk.sim.tasks import DROP_HEIGHT, Outcome, PinchTask, pad_distance, run_episode, world_of
from handsdk.skills import InterpolationSkill
from handsdk.skills.postures import load_postures
from handsdk.testing.fakes import FakeHand

POSTURES = load_postures("sphere_40")


def test_a_task_is_named_and_runs_only_on_its_postures() -> None:
    assert (PinchTask.twist(POSTURES).parameter, PinchTask.push(POSTURES).parameter) == (-1.0, 1.0)
    assert PinchTask(POSTURES, 0.5).name == "+0.5"
    assert PinchTask.translate(load_postures("sphere_40_translate")).parameter == 0.0
    with pytest.raises(ConfigurationError, match="does not run on postures 'sphere_40'"):
        PinchTask.translate(POSTURES)
    with pytest.raises(ConfigurationError, match="outside"):
        PinchTask(POSTURES, 2.0)


def test_the_outcome_keeps_every_value_the_judge_measured() -> None:
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        outcome = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, "twist")
        world = world_of(rig)
        np.testing.assert_array_equal(outcome.object_position, world.object_position())
        np.testing.assert_array_equal(outcome.joint_positions, world.hand_positions())
    assert outcome.success and outcome.grasped and outcome.reason == "success"
    assert outcome.object_position is not None and outcome.object_position[2] > DROP_HEIGHT
    active = list(INDEX + THUMB)
    joints = np.array(outcome.joint_positions)
    assert outcome.posture_error == pytest.approx(np.max(np.abs(joints[active] - POSTURES.goal(-1.0)[active])))
    for contact, expected, error in zip(outcome.final_contacts, POSTURES.final_contact(-1.0), outcome.contact_errors):
        assert contact is not None and error == pytest.approx(pad_distance(contact, expected))
    assert Outcome.from_record(json.loads(outcome.to_json())) == outcome


def test_records_written_before_the_measured_values_were_kept_still_load() -> None:
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        outcome = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, "push", max_steps=1)
    record = json.loads(outcome.to_json())
    del record["object_position"], record["joint_positions"]
    old = Outcome.from_record(record)
    assert old.object_position is None and old.joint_positions is None and old.success == outcome.success


def test_an_object_let_go_of_with_the_hand_open_is_dropped() -> None:
    task = PinchTask.push(POSTURES)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        task.place(rig, (0.0, 0.0, 0.0))
        rig.stage.release()  # type: ignore[attr-defined]
        for _ in range(40):  # 0.4 s: the open fingers do not catch it
            rig.hand.command(JointTarget(POSTURES.pregrasp))
            rig.tick()
        outcome = task.judge(rig, (0.0, 0.0, 0.0), 0, "none")
    assert outcome.dropped and not outcome.success and outcome.reason == "dropped"
    assert outcome.object_position is not None and outcome.object_position[2] < DROP_HEIGHT


def test_placing_and_judging_need_a_simulated_rig() -> None:
    config = parse_rig_config(seed_rig_config())
    rig = Rig(config, {("hand", ""): FakeHand()}, RigResources(config=config))
    with pytest.raises(ConfigurationError, match="no MuJoCo world"):
        PinchTask.twist(POSTURES).place(rig, (0.0, 0.0, 0.0))
    with pytest.raises(ConfigurationError, match="no MuJoCo world"):
        PinchTask.twist(POSTURES).judge(rig, (0.0, 0.0, 0.0), 0, "none")
