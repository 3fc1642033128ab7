"""What several world tests start from: the 40 mm sphere pinched at the start posture."""

from __future__ import annotations

from handsdk.sim.config import SimConfig
from handsdk.sim.world import World
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")


def pinched_world(config: SimConfig) -> World:
    """A world of ``config`` with the sphere placed centred and the fingers closed on it (0.3 s)."""
    world = World(config)
    world.define_stage_frame(POSTURES.start)
    world.reset(POSTURES.start, object_position=world.stage_to_world([0, 0, 0]))
    for _ in range(30):
        world.set_hand_targets(POSTURES.start)
        world.step_control()
    return world
