import numpy as np
import pytest
from sim_helpers import POSTURES, pinched_world

from handsdk.sim.config import SimConfig
from handsdk.sim.world import World


def test_control_period_must_be_whole_physics_steps():
    with pytest.raises(ValueError, match="whole number"):
        SimConfig(timestep=0.003, control_period=0.01)


def test_same_seed_same_run():
    runs = []
    for _ in range(2):
        world = pinched_world(SimConfig(seed=5))
        runs.append(np.concatenate([world.taxel_counts("index").ravel(), world.wrench("thumb")[0],
                                    world.hand_positions()]))
    np.testing.assert_array_equal(runs[0], runs[1])
    other = pinched_world(SimConfig(seed=6))
    assert not np.array_equal(runs[0][:72], other.taxel_counts("index").ravel())


def test_ideal_sensors_read_rest_counts_without_contact():
    world = World(SimConfig.ideal())
    counts = world.taxel_counts("index")
    np.testing.assert_array_equal(counts, np.tile(world.layout.rest_counts, (24, 1)))


def test_realistic_counts_are_whole_and_inside_16_bits():
    world = pinched_world(SimConfig())
    counts = world.taxel_counts("index")
    assert np.all(counts == np.rint(counts))
    assert counts.min() >= 0 and counts.max() <= 65535


def test_a_pinch_presses_taxels_and_loads_both_ft_sensors():
    from handsdk.sim.entities.fingertip import FINGERTIP_MASS

    world = pinched_world(SimConfig.ideal())
    for finger in ("index", "thumb"):
        forces = world.taxel_forces(finger)
        assert forces[:, 2].max() > 0.01, f"{finger} taxels feel nothing"
        assert forces[:, 2].min() >= -1e-9, "normal readings must be pressing (positive)"
        # The F/T sensor carries the fingertip: it reads the opposite of contact + weight.
        _, rot = world.fingertip_pose(finger)
        contact = sum(c.force for c in world.contacts(finger))
        weight = rot.T @ np.array([0.0, 0.0, -9.81]) * FINGERTIP_MASS
        force, _ = world.wrench(finger)
        np.testing.assert_allclose(force, -(contact + weight), atol=0.02)
        assert np.linalg.norm(contact) > 0.05


def test_saturation_clips_to_the_chip_range():
    world = World(SimConfig(tactile={"noise": False, "drift": False}))
    counts = world.taxels.counts(np.full((2, 24, 3), 1e3), dt=0.01)
    assert counts.max() == 65535


def test_drift_accumulates_only_when_switched_on():
    drifting = World(SimConfig(tactile={"noise": False}))
    steady = World(SimConfig(tactile={"noise": False, "drift": False}))
    zero = np.zeros((2, 24, 3))
    for _ in range(200):
        a = drifting.taxels.counts(zero, 0.01)
        b = steady.taxels.counts(zero, 0.01)
    assert np.abs(a - drifting.layout.rest_counts).max() > 2
    np.testing.assert_array_equal(b, np.tile(steady.layout.rest_counts, (2, 24, 1)))


def test_encoders_are_quantised_to_the_published_resolution():
    from handsdk.hands.allegro import ENCODER_RAD_PER_COUNT

    world = pinched_world(SimConfig())
    counts = world.hand_positions() / ENCODER_RAD_PER_COUNT
    np.testing.assert_allclose(counts, np.rint(counts), atol=1e-6)


@pytest.mark.parametrize("shape", ["sphere", "cylinder", "egg", "cube"])
@pytest.mark.parametrize("size", [0.02, 0.06])
def test_every_object_builds(shape, size):
    world = World(SimConfig.ideal(object={"shape": shape, "size": size}))
    assert world.model.body("object").mass[0] == pytest.approx(0.004)


@pytest.mark.parametrize("layout", ["seed_fingertip_24", "xela_uscuah_30", "xela_uspa44_16", "xela_uspa46_24"])
def test_every_layout_drives_the_simulated_fingertips(layout):
    world = pinched_world(SimConfig.ideal(tactile_layout=layout))
    n = world.layout.n_taxels
    assert world.taxel_counts("index").shape == (n, 3)
    assert world.taxel_forces("index")[:, 2].sum() > 0.05


def test_taxels_conserve_the_pad_force():
    world = pinched_world(SimConfig.ideal())
    for finger in ("index", "thumb"):
        pad = sum(c.force for c in world.contacts(finger) if c.geom == "pad")
        felt = world.taxel_forces(finger)[:, 2].sum()
        assert felt == pytest.approx(np.linalg.norm(pad), rel=0.1)


def test_snapshot_and_restore_replay_the_same_physics():
    world = pinched_world(SimConfig.ideal())
    snap = world.snapshot()
    for _ in range(20):
        world.step_control()
    first = world.object_position()
    world.restore(snap)
    for _ in range(20):
        world.step_control()
    np.testing.assert_array_equal(world.object_position(), first)


def test_encoder_error_is_off_by_default_and_the_links_are_where_the_encoders_say():
    world = pinched_world(SimConfig.ideal())
    np.testing.assert_array_equal(world.hand_positions(), world.link_positions())


def test_encoder_error_hides_where_the_links_are_from_the_readings():
    bound = 0.03
    free = World(SimConfig.ideal(sensors={"ft_noise": False, "encoder_quantise": False, "encoder_error": bound}))
    free.reset(POSTURES.pregrasp, object_position=[0.3, 0.0, 0.2])  # out of the hand's reach
    for _ in range(50):
        free.set_hand_targets(POSTURES.pregrasp)
        free.step_control()
    error = free.link_positions() - free.hand_positions()
    # the PD servos the reading: it holds the target, the link misses it by the drawn error
    np.testing.assert_allclose(free.hand_positions(), POSTURES.pregrasp, atol=2e-3)
    assert np.all(np.abs(error) <= bound + 2e-3)
    assert np.abs(error).max() > bound / 3
    np.testing.assert_allclose(error, free.encoder_offsets, atol=2e-3)


def test_encoder_error_is_drawn_once_per_placement():
    config = SimConfig.ideal(sensors={"encoder_error": 0.02})
    world = World(config)
    world.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
    first = world.encoder_offsets.copy()
    world.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
    np.testing.assert_array_equal(world.encoder_offsets, first)  # a retry meets the same hand
    world.reset(POSTURES.start, object_position=[0.1, 0.001, 0.2])
    assert np.abs(world.encoder_offsets - first).max() > 1e-3  # another placement, another draw
    other_seed = World(SimConfig.ideal(seed=1, sensors={"encoder_error": 0.02}))
    other_seed.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
    assert np.abs(other_seed.encoder_offsets - first).max() > 1e-3


def test_encoder_error_leaves_the_other_effects_draws_unchanged():
    plain, erring = (pinched_world(SimConfig(seed=3, sensors=s)) for s in ({}, {"encoder_error": 0.01}))
    assert plain.rng.bit_generator.state == erring.rng.bit_generator.state


def test_restore_brings_back_the_encoder_error():
    world = World(SimConfig.ideal(sensors={"encoder_error": 0.02}))
    world.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
    snap, first = world.snapshot(), world.hand_positions()
    world.reset(POSTURES.start, object_position=[0.1, 0.002, 0.2])
    world.restore(snap)
    np.testing.assert_array_equal(world.hand_positions(), first)


def test_encoder_error_is_bounded():
    with pytest.raises(ValueError):
        SimConfig(sensors={"encoder_error": -0.01})
    with pytest.raises(ValueError):
        SimConfig(sensors={"encoder_error": 0.5})


def test_exact_encoders_suspends_the_draw_for_a_model_of_the_nominal_hand():
    world = World(SimConfig.ideal(sensors={"encoder_error": 0.02}))
    with world.exact_encoders():
        world.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
        np.testing.assert_array_equal(world.encoder_offsets, np.zeros(16))
    world.reset(POSTURES.start, object_position=[0.1, 0.0, 0.2])
    assert np.abs(world.encoder_offsets).max() > 0
