"""TWENDY-ONE episodes: recorded from the MuJoCo rig in the standard format, replayed through the
same interfaces (motors, springs, joints, skin, F/T), and the kits passing on replay."""

import json

import h5py
import numpy as np
import pytest

from handsdk.data.recorder import Recorder
from handsdk.interfaces import JointTarget
from handsdk.replay.backends import replay_rig_config
from handsdk.rig import Rig
from handsdk.sim.twendy_backends import twendy_rig_config
from handsdk.testing import check_force_torque, check_hand, check_tactile_array


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    root = tmp_path_factory.mktemp("twendy")
    with Rig.from_config(twendy_rig_config()) as rig, Recorder(rig, root, progress=False) as rec:
        rig.hand.activate()
        with rec.episode(task="regrasp_baseline") as ep:
            target = np.array(rig.hand.read().positions)
            for k in range(60):
                target[1] = 0.3 + 0.004 * k
                obs = rig.observe()
                ep.record(obs, rig.hand.command(JointTarget(target)))
                rig.tick()
    return sorted(root.glob("*.h5"))[0]


def test_the_episode_holds_motors_springs_joints_skin_and_ft(episode):
    with h5py.File(episode, "r") as f:
        assert f["streams/hand/positions"].shape == (60, 13)
        assert f["streams/hand/spring_displacements"].shape == (60, 6)
        assert f["streams/hand/joint_angles"].shape == (60, 16)
        assert f["streams/hand/spring_displacements"].attrs["unit"] == "rad"
        assert f["streams/tactile/skin/counts"].shape == (60, 241, 3)
        assert f["streams/force_torque/thumb/force"].shape[1] == 3
        meta = json.loads(f.attrs["hand"])
        assert len(meta["transmission"]["joint_names"]) == 16 and len(meta["transmission"]["springs"]) == 6


def test_replay_serves_what_was_recorded(episode):
    with h5py.File(episode, "r") as f:
        recorded = f["streams/hand/joint_angles"][:]
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        assert rig.hand.spec.transmission is not None and rig.hand.spec.n_springs == 6
        state = rig.hand.read()
        np.testing.assert_array_equal(state.joint_angles, recorded[0])
        assert rig.tactile["skin"].read().counts.shape == (241, 3)


def test_kits_pass_on_replay(episode):
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        check_tactile_array(lambda: rig.tactile["skin"], advance=rig.tick)
        check_force_torque(lambda: rig.force_torque["index"], advance=rig.tick)
    with Rig.from_config({**replay_rig_config(str(episode)),
                          "hand": {"episode": str(episode), "follow_commands": True}}) as rig:
        report = check_hand(rig.hand, advance=rig.tick, settle_steps=5)
        assert report.passed, str(report)
