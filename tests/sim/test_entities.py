"""The world composed from parts: a fingertip module added as one class and a configuration line,
and the registry's errors for names it does not know."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest
from sim_helpers import pinched_world

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import SimConfig
from handsdk.sim.entities.base import FingertipModule, new_spec
from handsdk.sim.entities.ft_sensor import add_ft_sensor
from handsdk.sim.entities.registry import FINGERTIPS, HANDS
from handsdk.sim.world import World

CAPSULE_MASS = 0.02  # kg


class CapsuleTip(FingertipModule):
    """A new fingertip module, whole: a hard capsule with an F/T sensor and no taxels."""

    contact_geoms = ("shell",)
    force_torque = ("load_force", "load_torque")
    pad_centre = "centre"

    def __init__(self, config: SimConfig) -> None:
        self.radius = 0.011

    def build(self) -> mujoco.MjSpec:
        spec = new_spec()
        tip = spec.worldbody.add_body(name=self.body)
        tip.add_geom(name="shell", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[self.radius, 0.008, 0],
                     pos=[0, 0, 0.014], mass=CAPSULE_MASS, condim=4, friction=[1.0, 0.005, 0.0001])
        tip.add_site(name="load")
        tip.add_site(name="centre", pos=[self.radius, 0, 0.014])
        add_ft_sensor(spec, "load", "load")
        return spec

    def pad_coordinates(self, point: np.ndarray) -> tuple[float, float]:
        return float(point[2] - 0.014), float(np.arctan2(point[1], point[0]))


@pytest.fixture
def capsule():
    FINGERTIPS.register("test_capsule")(CapsuleTip)
    yield "test_capsule"
    FINGERTIPS.unregister("test_capsule")



def test_a_new_fingertip_module_is_a_class_and_a_configuration_line(capsule):
    world = pinched_world(SimConfig.ideal(fingertips={"index": capsule, "thumb": "uskin"}))
    assert isinstance(world.fingertips["index"], CapsuleTip)
    contacts = world.contacts("index")
    assert contacts and {c.geom for c in contacts} == {"shell"}
    # its F/T sensor is read like the uSkin's: the opposite of contact and weight
    _, rot = world.fingertip_pose("index")
    contact = sum(c.force for c in contacts)
    weight = rot.T @ np.array([0.0, 0.0, -9.81]) * CAPSULE_MASS
    np.testing.assert_allclose(world.wrench("index")[0], -(contact + weight), atol=0.02)
    height, _ = world.contact_location("index")
    assert abs(height) < 0.015
    # the other finger keeps the seeds' skin
    assert world.tactile_fingers == ("thumb",)
    assert world.taxel_forces("thumb")[:, 2].sum() > 0.05
    assert not world.is_dropped()


def test_a_fingertip_without_taxels_says_which_have_them(capsule):
    world = World(SimConfig.ideal(fingertips={"index": capsule, "thumb": "uskin"}))
    with pytest.raises(ConfigurationError, match="index.*no taxels.*thumb"):
        world.taxel_counts("index")
    with pytest.raises(ConfigurationError, match="middle.*no F/T sensor"):
        world.wrench("middle")


def test_the_sim_backends_refuse_a_sensor_the_fingertip_lacks(capsule):
    from handsdk.sim.backends import MujocoForceTorque, MujocoTactileArray

    world = World(SimConfig.ideal(fingertips={"index": capsule, "thumb": "uskin"}))
    with pytest.raises(ConfigurationError, match="no taxels"):
        MujocoTactileArray("index", world, "index")
    with pytest.raises(ConfigurationError, match="no F/T sensor"):
        MujocoForceTorque("ring", world, "ring")
    assert MujocoForceTorque("index", world, "index").fingertip == "index"


def test_any_finger_can_carry_a_module_and_the_rest_wear_the_bare_tip():
    world = World(SimConfig.ideal(fingertips={"index": "uskin", "middle": "uskin", "thumb": "uskin"}))
    assert world.tactile_fingers == ("index", "middle", "thumb")  # the hand's finger order
    assert type(world.fingertips["ring"]).__name__ == "RoundFingertip"
    assert world.taxel_counts("middle").shape == (world.layout.n_taxels, 3)
    assert world.contacts("ring") == []


def test_the_default_scene_is_the_seeds():
    world = World(SimConfig.ideal())
    assert world.tactile_fingers == world.ft_fingers == ("index", "thumb")
    assert world.hand.pinch == ("index", "thumb")
    assert {f: type(t).__name__ for f, t in world.fingertips.items()} == {
        "index": "USkinFingertip", "middle": "RoundFingertip", "ring": "RoundFingertip", "thumb": "USkinFingertip"}


def test_an_unknown_fingertip_module_names_the_known_ones():
    with pytest.raises(ConfigurationError, match=r"unknown fingertip module 'gecko'.*sim.fingertips.*round.*uskin"):
        World(SimConfig(fingertips={"index": "gecko"}))


def test_an_unknown_hand_names_the_known_ones():
    with pytest.raises(ConfigurationError, match=r"unknown hand 'shadow' in sim.hand; known: .*allegro"):
        World(SimConfig(hand="shadow"))


def test_a_finger_the_hand_lacks_is_refused():
    with pytest.raises(ConfigurationError, match=r"\['pinky'\].*index, middle, ring, thumb"):
        World(SimConfig(fingertips={"pinky": "uskin"}))


def test_a_name_is_registered_once(capsule):
    class Other(CapsuleTip):
        pass

    FINGERTIPS.register(capsule)(CapsuleTip)  # the same factory again: harmless
    with pytest.raises(ConfigurationError, match="already registered"):
        FINGERTIPS.register(capsule)(Other)
    assert capsule in FINGERTIPS.names() and "allegro" in HANDS.names()


def test_a_plugin_module_that_fails_to_import_is_named_by_the_failed_look_up(monkeypatch):
    from handsdk.sim.entities import registry

    monkeypatch.setitem(registry._broken, "handsdk.sim.entities.gecko", "ImportError: no module named 'setae'")
    with pytest.raises(ConfigurationError, match="gecko did not import.*setae"):
        FINGERTIPS.create("gecko", SimConfig())


def test_world_misuse_raises_typed_errors():
    world = World(SimConfig.ideal())
    with pytest.raises(ConfigurationError, match="whole number"):
        world.tick(0.0015)
    with pytest.raises(ConfigurationError, match="driven by 'pd'"):
        world.set_hand_torques(np.zeros(16))
    with pytest.raises(ConfigurationError, match="no finger 'pinky'"):
        world.fingertip_pose("pinky")


def test_the_configuration_loads_without_mujoco():
    code = "import sys, handsdk.sim.config as c; c.SimConfig(); assert 'mujoco' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


GECKO_FILE = '''
import mujoco
from handsdk.sim.entities.base import FingertipModule, new_spec
from handsdk.sim.entities.registry import FINGERTIPS


@FINGERTIPS.register("gecko")
class GeckoTip(FingertipModule):
    contact_geoms = ("setae",)

    def __init__(self, config):
        pass

    def build(self):
        spec = new_spec()
        tip = spec.worldbody.add_body(name=self.body)
        tip.add_geom(name="setae", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.012, 0, 0], pos=[0, 0, 0.012],
                     mass=0.01)
        return spec
'''


def test_a_file_dropped_in_the_entities_package_is_found(tmp_path, monkeypatch):
    import handsdk.sim.entities as package
    from handsdk.sim.entities import registry

    (tmp_path / "gecko_tip.py").write_text(GECKO_FILE)
    monkeypatch.setattr(package, "__path__", [*package.__path__, str(tmp_path)])
    monkeypatch.setattr(registry, "_discovered", False)
    try:
        world = World(SimConfig.ideal(fingertips={"index": "gecko", "thumb": "uskin"}))
        assert type(world.fingertips["index"]).__name__ == "GeckoTip"
        assert world.model.geom("index_setae").size[0] == pytest.approx(0.012)
    finally:
        FINGERTIPS.unregister("gecko")
        sys.modules.pop("handsdk.sim.entities.gecko_tip", None)


def test_a_module_that_declares_what_it_does_not_build_is_refused(capsule):
    class Forgetful(CapsuleTip):
        contact_geoms = ("shell", "rim")

    FINGERTIPS.register("test_forgetful")(Forgetful)
    try:
        with pytest.raises(ConfigurationError, match="geom 'index_rim', but its spec builds none"):
            World(SimConfig(fingertips={"index": "test_forgetful"}))
    finally:
        FINGERTIPS.unregister("test_forgetful")


def test_configurations_of_the_same_parts_hash_alike():
    assert hash(SimConfig()) == hash(SimConfig(fingertips={"thumb": "uskin", "index": "uskin"}))
    assert SimConfig() != SimConfig(fingertips={"index": "uskin"})
