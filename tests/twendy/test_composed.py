"""The TWENDY-ONE as an entity of the composed world: the standard MuJoCo backends serve it, and
the entity protocol's motors, springs, coupling, own fingertips and skin are read generically."""

import numpy as np
import pytest

from handsdk.backends import RigResources
from handsdk.hands import twendy_one as t1
from handsdk.interfaces import ConfigurationError, JointTarget
from handsdk.rig import Rig
from handsdk.sim.backends import WORLD_KEY, MujocoHand, MujocoTactileArray
from handsdk.sim.config import SimConfig
from handsdk.sim.entities.registry import HANDS
from handsdk.sim.tasks import world_of
from handsdk.sim.twendy_backends import twendy_one_mujoco_rig_config, twendy_rig_config, twendy_world
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld
from handsdk.sim.world import World
from handsdk.testing import check_force_torque, check_hand, check_stage, check_tactile_array

CUBE = {"shape": "cube", "size": 0.04, "mass": 0.2}
PRESSED_CUBE_AT = (0.06, 0.03, 0.27)  # m, world: where the stage holds it against the index


@pytest.fixture
def rig():
    rig = Rig.from_config(twendy_one_mujoco_rig_config(tactile={"noise": False}, sensors={"ft_noise": False}))
    yield rig
    rig.close()


def test_the_registry_knows_the_twendy_one():
    assert "twendy_one" in HANDS.names()


def test_the_standard_backends_pass_the_kits(rig):
    assert type(rig.hand) is MujocoHand and type(rig.tactile["skin"]) is MujocoTactileArray
    assert check_hand(rig.hand, advance=rig.tick).passed
    check_tactile_array(lambda: rig.tactile["skin"], advance=rig.tick)
    check_force_torque(lambda: rig.force_torque["index"], advance=rig.tick)
    check_stage(lambda: rig.stage, advance=rig.tick)


def test_a_pressed_finger_shows_its_spring_through_the_standard_hand(rig):
    rig.connect()
    world_of(rig).reset(object_position=PRESSED_CUBE_AT)
    rig.activate()
    target = np.array(t1.HOME)
    mp1 = t1.MOTOR_NAMES.index("index_mp1")
    for _ in range(120):
        target[mp1] = min(target[mp1] + 0.02, 1.5)
        rig.hand.command(JointTarget(target))
        rig.tick()
    state = rig.hand.read()
    assert state.spring_displacements is not None and state.joint_angles is not None
    assert state.positions.shape == (13,) and state.joint_angles.shape == (16,)
    assert state.spring_displacements[t1.SPRING_JOINTS.index("index_mp1")] > 0.02
    assert state.joint_angles[t1.JOINT_NAMES.index("index_mp1")] < state.positions[mp1] - 0.02
    assert rig.hand.spec.joint_angles(state) is state.joint_angles
    skin = rig.tactile["skin"].read()
    assert skin.counts[:, 2].sum() > 0 and not skin.counts[:, :2].any()  # pressure only, in z


def test_the_composed_world_reads_the_skin_fingertips_and_coupling():
    world = World(SimConfig.ideal(hand="twendy_one", fingertips={}, timestep=0.002, object=CUBE))
    world.reset(object_position=PRESSED_CUBE_AT)
    leader, ratio = world.hand.followers["middle_dip_drive"]
    drive, pip = (world.data.joint(name).qpos[0] for name in ("middle_dip_drive", leader))
    assert drive == pytest.approx(ratio * pip) and pip > 0.1  # the coupled joint set with its leader
    target = np.array(t1.HOME)
    target[t1.MOTOR_NAMES.index("index_pip")] = 1.5  # curls the fingertip onto the cube
    world.set_hand_targets(target)
    for _ in range(80):
        world.step_control()
    normal = world.taxel_forces("skin")[:, 2]
    counts = world.taxel_counts("skin")[:, 2]
    per_newton = world.hand.skins["skin"].counts_per_newton
    assert normal.sum() > 0.5
    np.testing.assert_allclose(counts, np.clip(normal * per_newton, 0, 2**t1.SKIN_BITS - 1))
    assert world.contacts("index") and world.contact_location("index") is not None
    force, _ = world.wrench("index")
    assert np.linalg.norm(force) > 0.1
    assert world.tactile_layout("skin").n_taxels == t1.N_SKIN_SENSORS
    with pytest.raises(ConfigurationError, match="skin"):
        world.taxel_counts("thumb")  # the thumb has no taxels of its own; the message names the skin


def test_configuration_errors_name_what_the_hand_has():
    with pytest.raises(ConfigurationError, match="tip mount"):
        World(SimConfig.ideal(hand="twendy_one", fingertips={"index": "uskin"}))
    with pytest.raises(ConfigurationError, match="hand_parameters"):
        World(SimConfig.ideal(hand_parameters={"dip_stiffness": 2.0}))  # the Allegro takes none
    with pytest.raises(ConfigurationError, match="unknown TWENDY-ONE parameter"):
        World(SimConfig.ideal(hand="twendy_one", fingertips={}, hand_parameters={"dip_stifness": 2.0}))
    with pytest.raises(ConfigurationError, match="position servos"):
        World(SimConfig.ideal(hand="twendy_one", fingertips={}, hand_drive="torque"))


def test_twendy_world_is_the_composed_world_with_the_hands_config():
    config = TwendySimConfig.ideal(model={"dip_stiffness": 3.0}, seed=5)
    twendy, plain = TwendyWorld(config), World(config.sim_config())
    assert isinstance(twendy, World) and twendy.config == plain.config
    assert twendy.model.jnt_stiffness[twendy.model.joint("index_dip_spring").id] == 3.0
    for world in (twendy, plain):
        world.reset(object_position=PRESSED_CUBE_AT)
        target = np.array(t1.HOME) + 0.3
        world.set_hand_targets(np.clip(target, twendy.hand_spec.lower, twendy.hand_spec.upper))
        for _ in range(30):
            world.step_control()
    np.testing.assert_array_equal(twendy.data.qpos, plain.data.qpos)
    np.testing.assert_array_equal(twendy.skin_counts(), plain.taxel_counts("skin"))


def test_a_twendy_rig_is_one_world_that_the_sim_tasks_find():
    with Rig.from_config(twendy_rig_config(noise=False)) as rig:
        assert isinstance(world_of(rig), TwendyWorld) and world_of(rig) is rig.hand.world  # type: ignore[attr-defined]
    resources = RigResources(config=None)
    resources.shared[WORLD_KEY] = World(SimConfig.ideal())
    with pytest.raises(ConfigurationError, match="not the TWENDY-ONE"):
        twendy_world(resources)
