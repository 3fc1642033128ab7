"""The TWENDY-ONE in MuJoCo: coupling, springs, skin and F/T, and the conformance kits."""

import numpy as np
import pytest

from handsdk.hands import twendy_one as t1
from handsdk.interfaces import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.entities.twendy_one import cell_pose, skin_cells
from handsdk.sim.twendy_backends import twendy_rig_config
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld, skin_patches
from handsdk.testing import check_force_torque, check_hand, check_stage, check_tactile_array


@pytest.fixture
def rig():
    rig = Rig.from_config(twendy_rig_config(noise=False))
    yield rig
    rig.close()


def test_hand_kit_passes(rig):
    report = check_hand(rig.hand, advance=rig.tick)
    assert report.passed, str(report)


def test_tactile_kit_passes_on_the_skin(rig):
    check_tactile_array(lambda: rig.tactile["skin"], advance=rig.tick)


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_force_torque_kit_passes(rig, name):
    check_force_torque(lambda: rig.force_torque[name], advance=rig.tick)


def test_stage_kit_passes(rig):
    check_stage(lambda: rig.stage, advance=rig.tick)


def test_states_carry_motors_springs_and_joints(rig):
    rig.connect()
    state = rig.hand.read()
    spec = rig.hand.spec
    assert state.positions.shape == (13,) and state.spring_displacements.shape == (6,)
    assert state.joint_angles.shape == (16,)
    assert spec.joint_angles(state) is state.joint_angles
    dip, pip = t1.JOINT_NAMES.index("index_dip"), t1.JOINT_NAMES.index("index_pip")
    assert (dip, pip) in {tuple(sorted(g, reverse=True)) for g in spec.transmission.coupled()}


def test_a_pressed_finger_shows_spring_displacement_and_joints_below_motors():
    """The index flexes against a fixed object: its MP1 spring gives, the joint lags its motor."""
    world = TwendyWorld(TwendySimConfig.ideal(object={"shape": "cube", "size": 0.04, "mass": 0.2}))
    patches = skin_patches()
    cells = skin_cells(world.layout.cells, patches)
    motors = np.array(t1.HOME)
    world.reset(motors, object_position=(0.06, 0.03, 0.27))  # the stage holds the cube rigidly
    mp1 = t1.MOTOR_NAMES.index("index_mp1")
    target = motors.copy()
    for _ in range(150):
        target[mp1] = min(target[mp1] + 0.02, 1.5)
        world.set_motor_targets(target)
        world.step_control()
    springs, joints, m = world.spring_displacements(), world.joint_angles(), world.motor_positions()
    k = t1.SPRING_JOINTS.index("index_mp1")
    assert springs[k] > 0.05
    assert joints[t1.JOINT_NAMES.index("index_mp1")] < m[mp1] - 0.05
    assert world.skin_forces().sum() > 0.5  # the skin over the pressed links feels it
    links = {patches[k]["link"] for k, _, _ in
             (cells[n] for n in np.flatnonzero(world.skin_forces() > 0.01))}
    assert any(link.startswith("index") for link in links)  # where the cube touches, not elsewhere
    assert not any(link.startswith(("thumb", "palm", "little")) for link in links)


def test_a_free_finger_keeps_its_springs_relaxed_and_the_dip_follows_the_pip():
    world = TwendyWorld(TwendySimConfig.ideal())
    world.reset(object_position=(0.3, 0.0, 0.3))  # out of reach
    target = np.array(t1.HOME)
    target[t1.MOTOR_NAMES.index("middle_pip")] = 1.0
    world.set_motor_targets(target)
    for _ in range(100):
        world.step_control()
    joints = world.joint_angles()
    assert np.max(np.abs(world.spring_displacements())) < 0.02
    assert joints[t1.JOINT_NAMES.index("middle_dip")] == pytest.approx(1.0, abs=0.03)


def test_model_overrides_change_the_model_and_unknown_names_are_refused():
    stiff = TwendyWorld(TwendySimConfig.ideal(model={"dip_stiffness": 3.0}))
    spring = stiff.model.joint("index_dip_spring")
    assert stiff.model.jnt_stiffness[spring.id] == 3.0
    with pytest.raises(ConfigurationError, match="unknown TWENDY-ONE parameter"):
        TwendyWorld(TwendySimConfig.ideal(model={"dip_stifness": 3.0}))


def test_every_number_no_source_gives_is_an_estimate_with_its_reasoning():
    for name, fact in t1.FACTS.items():
        assert bool(fact.source) != bool(fact.estimate), name
    assert "hand_length" not in t1.estimates() and "dip_stiffness" in t1.estimates()


def test_the_hardware_page_lists_every_estimate():
    from pathlib import Path

    page = (Path(__file__).parents[2] / "docs" / "hardware" / "twendy-one.md").read_text()
    missing = [name for name in t1.estimates() if f"`{name}`" not in page and
               f"`{name.rsplit('_', 1)[0]}_lower`" not in page]
    assert not missing


def test_the_skin_has_241_sensors_over_the_links_and_the_fingertips_are_densest():
    world = TwendyWorld(TwendySimConfig.ideal())
    patches = skin_patches()
    cells = skin_cells(world.layout.cells, patches)
    assert len(cells) == t1.N_SKIN_SENSORS
    density: dict[str, list[float]] = {}
    for k, row, col in cells:
        _, _, half = cell_pose(patches[k], row, col, world.params)
        kind = "fingertip" if patches[k]["link"].endswith("fingertip") else patches[k]["link"].split("_")[-1]
        density.setdefault(kind, []).append(1.0 / (4 * half[0] * half[1]))  # sensors per m^2
    tips = np.mean(density.pop("fingertip"))
    assert all(tips > np.mean(v) for v in density.values())
    assert sum(1 for k, _, _ in cells if patches[k]["link"].endswith("fingertip")) == 4 * 36


def test_the_spec_serves_springs_and_joints_for_any_hand():
    from handsdk.hands.allegro import allegro_spec
    from handsdk.interfaces import HandState, ProtocolError

    allegro = allegro_spec()
    state = HandState(0.0, "h", np.zeros(16), np.zeros(16))
    assert allegro.spring_displacements(state).shape == (0,)
    assert allegro.joint_angles(state) is state.positions
    twendy = t1.twendy_one_spec()
    bare = HandState(0.0, "h", np.full(13, 0.5), np.zeros(13))
    with pytest.raises(ProtocolError):
        twendy.spring_displacements(bare)
    sprung = HandState(0.0, "h", np.full(13, 0.5), np.zeros(13), spring_displacements=np.full(6, 0.1))
    joints = twendy.joint_angles(sprung)
    assert joints[t1.JOINT_NAMES.index("index_mp1")] == pytest.approx(0.4)
    assert joints[t1.JOINT_NAMES.index("index_pip")] == pytest.approx(0.5)
    assert joints[t1.JOINT_NAMES.index("thumb_ip")] == pytest.approx(0.5)
