"""The world's batched readout (one gather of every sensor's outputs and one draw of every
sensor's noise per step) gives exactly what each sensor computed on its own, draw for draw; the
rig's samples are those readouts; and a sample keeps what it was given."""

from __future__ import annotations

import numpy as np
import pytest

from handsdk.config import seed_rig_config
from handsdk.interfaces import HandState, JointTarget
from handsdk.rig import Rig
from handsdk.sim.config import SimConfig
from handsdk.sim.tasks import place_and_grasp, world_of
from handsdk.sim.world import World
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")


def pinched(config: SimConfig) -> World:
    world = World(config)
    world.define_stage_frame(POSTURES.start)
    world.reset(POSTURES.start, object_position=world.stage_to_world([0, 0, 0]))
    for _ in range(20):
        world.set_hand_targets(POSTURES.start)
        world.step_control()
    return world


def sensor_by_sensor(world: World) -> tuple[np.ndarray, list[np.ndarray]]:
    """The readout as each sensor draws its own noise: the F/T's, then each taxel group's."""
    s = world.config.sensors
    wrench = np.array(world.data.sensordata[world._ft_index]).reshape(len(world.ft_fingers), 6)
    if s.ft_noise:
        wrench += world.rng.normal(0.0, 1.0, wrench.shape) * np.array([s.ft_noise_force] * 3 + [s.ft_noise_torque] * 3)
    counts = []
    for group in world._taxel_groups:
        rows, cols = group.layout.grid_shape
        binned = world.data.sensordata[group.sensordata].reshape(len(group.fingers), 3, rows, cols)
        counts.append(group.model.counts(group.model.forces(binned), world.config.control_period))
    return wrench, counts


@pytest.mark.parametrize("config", [SimConfig(seed=4), SimConfig.ideal(),
                                    SimConfig(seed=4, sensors={"ft_noise": False})], ids=["realistic", "ideal", "no-ft-noise"])
def test_batched_readout_draws_as_the_sensors_did(config: SimConfig) -> None:
    batched, alone = pinched(config), pinched(config)
    for _ in range(5):  # drift accumulates: several steps
        batched.step_control()
        alone.step_control()
        wrench, counts = sensor_by_sensor(alone)
        for row, finger in enumerate(batched.ft_fingers):
            np.testing.assert_array_equal(np.concatenate(batched.wrench(finger)), wrench[row])
        for group, expected in zip(batched._taxel_groups, counts, strict=True):
            for row, finger in enumerate(group.fingers):
                np.testing.assert_array_equal(batched.taxel_counts(finger), expected[row])
    assert batched.rng.random() == alone.rng.random()  # and left the generator where they did


def test_the_rigs_samples_are_the_worlds_readouts_and_stay_as_read() -> None:
    with Rig.from_config(seed_rig_config()) as rig:
        world = world_of(rig)
        place_and_grasp(rig, POSTURES, (0.0, 0.0, 0.0))
        obs = rig.observe()
        np.testing.assert_array_equal(obs.tactile["index"].counts, world.taxel_counts("index"))
        np.testing.assert_array_equal(obs.wrenches["thumb"].vector, np.concatenate(world.wrench("thumb")))
        np.testing.assert_array_equal(obs.hand.positions, world.hand_positions())
        kept = {"counts": obs.tactile["index"].counts.copy(), "force": obs.wrenches["index"].force.copy(),
                "positions": obs.hand.positions.copy()}
        for _ in range(3):
            rig.hand.command(JointTarget(POSTURES.start + 0.01))
            rig.tick()
            later = rig.observe()
        assert not np.array_equal(later.tactile["index"].counts, kept["counts"])  # noise, at least
        np.testing.assert_array_equal(obs.tactile["index"].counts, kept["counts"])
        np.testing.assert_array_equal(obs.wrenches["index"].force, kept["force"])
        np.testing.assert_array_equal(obs.hand.positions, kept["positions"])
        for array in (obs.tactile["index"].counts, obs.tactile["index"].forces, obs.wrenches["index"].torque,
                      obs.hand.velocities):
            assert not array.flags.writeable


def test_a_sample_shares_only_arrays_nothing_else_can_write() -> None:
    owned = np.arange(16.0)
    owned.setflags(write=False)
    assert HandState(0.0, "h", owned, owned).positions is owned  # read-only and its own: shared
    writable = np.arange(16.0)
    view = writable[:]
    view.setflags(write=False)  # read-only, but writable through its base
    state = HandState(0.0, "h", view, np.broadcast_to(np.zeros(1), (16,)))
    writable[0] = 99.0
    assert state.positions[0] == 0.0 and state.positions is not view
    assert not state.positions.flags.writeable and not state.velocities.flags.writeable
