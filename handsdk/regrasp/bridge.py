"""The regrasp in the loop on the twendy-bridge driver, against its emulator: the skill sees the
hand, the skin and the fingertip F/T only through the UDP driver, at 100 Hz in real time, as it
would on the real controller.

The emulator's MuJoCo world plays the hand and the experimenter: before the session the stage
places the object and the hand closes on it (as :func:`~handsdk.sim.tasks.twendy_regrasp.run_regrasp_trial`
does), then the skill runs over the driver; the final grasp is judged on the world as there.
"""

from __future__ import annotations

import time

import numpy as np

from handsdk.regrasp.demonstrations import OBJECT_MASS
from handsdk.regrasp.evaluation import Trial
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.emulators.twendy_bridge import TwendyBridgeEmulator
from handsdk.sim.tasks.twendy_regrasp import MIN_TURN, fingertip_turn, regrasp_postures
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld
from handsdk.skills.base import Skill


def bridge_rig_config(host: str, port: int) -> dict[str, object]:
    where = {"host": host, "port": port}
    return {"name": "seed000_twendy_bridge", "backend": "twendy_bridge", "control_period": 0.01,
            "hand": {**where, "state_timeout_s": 0.5}, "tactile": {"skin": where},
            "force_torque": {"index": {**where, "fingertip": "index"}, "thumb": {**where, "fingertip": "thumb"}}}


def _grasp(world: TwendyWorld, trial: Trial) -> None:
    postures = regrasp_postures(trial.shape, trial.size)
    world.define_stage_frame(postures.centre)
    world.reset(postures.pre_grasp, object_position=world.stage_to_world(np.asarray(trial.offset)))
    for k in range(60):
        world.set_motor_targets(postures.pre_grasp + (postures.start - postures.pre_grasp) * min(1.0, k / 40))
        world.tick(world.config.control_period)
    world.release_object()
    world.set_motor_targets(postures.start)
    for _ in range(30):
        world.tick(world.config.control_period)


def run_bridge_trial(trial: Trial, skill: Skill, seed: int = 0) -> tuple[bool, bool, float, int]:
    """(success, held, fingertip turn deg, control steps) of one trial over the bridge."""
    obj = ObjectConfig(shape=trial.shape, size=trial.size, mass=OBJECT_MASS)
    world = TwendyWorld(TwendySimConfig(seed=seed, object=obj))
    _grasp(world, trial)
    with TwendyBridgeEmulator(world=world, watchdog_s=0.5, seed=seed) as emulator:
        host, port = emulator.address
        with Rig.from_config(bridge_rig_config(host, port)) as rig:
            rig.hand.activate()
            time.sleep(0.05)
            obs = rig.observe()
            skill.reset(obs)
            next_tick = time.monotonic()
            while not skill.done:
                rig.hand.command(skill.step(obs))
                next_tick += 0.01
                time.sleep(max(0.0, next_tick - time.monotonic()))
                obs = rig.observe()
    held = not world.is_dropped() and world.touches("index") and world.touches("thumb")
    turn = fingertip_turn(world)
    return held and turn >= MIN_TURN, held, turn, skill.info.steps
