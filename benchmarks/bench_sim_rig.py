"""Control steps per second of the full sim rig vs raw ``mujoco.mj_step`` on the same model.

Two rig numbers: ``rig.tick()`` alone (the physics with the rig's stage, PD and sensors in the
model), and the full step a skill loop makes every 10 ms: ``rig.observe()`` (hand, two tactile
arrays, two F/T sensors, with every sensor effect on), ``rig.hand.command()`` through the safety
layer, and ``rig.tick()``. The baseline steps the same compiled model from the same grasped state by
the same number of physics steps, with nothing else. Both run in this process, in interleaved blocks
of 100 (so a busy machine slows both alike), on one core.

    python benchmarks/bench_sim_rig.py [N]
"""

from __future__ import annotations

import copy
import sys
import time

import mujoco

from handsdk.config import seed_rig_config
from handsdk.interfaces import JointTarget
from handsdk.rig import Rig
from handsdk.sim.tasks import place_and_grasp, world_of
from handsdk.skills.postures import load_postures


def main(n: int = 5000) -> None:
    postures = load_postures("sphere_40")
    with Rig.from_config(seed_rig_config()) as rig:
        world = world_of(rig)
        place_and_grasp(rig, postures, (0.0, 0.0, 0.0))
        model, data = world.model, copy.copy(world.data)
        substeps = world.config.substeps
        target = JointTarget(postures.start)

        # Interleave short blocks of each, so a busy machine slows them alike.
        raw = tick = full = 0.0
        block = 100
        for _ in range(n // block):
            t0 = time.perf_counter()
            for _ in range(block):
                mujoco.mj_step(model, data, nstep=substeps)
            t1 = time.perf_counter()
            for _ in range(block):
                rig.tick()
            t2 = time.perf_counter()
            for _ in range(block):
                rig.observe()
                rig.hand.command(target)
                rig.tick()
            t3 = time.perf_counter()
            raw, tick, full = raw + t1 - t0, tick + t2 - t1, full + t3 - t2
        n = (n // block) * block
        assert not world.is_dropped()

    simulated = n * rig.period
    print(f"rig.tick vs raw mj_step x{substeps}: {n / tick:,.0f} vs {n / raw:,.0f} control steps/s, "
          f"cost ratio {tick / raw:.2f} (N={n})")
    print(f"rig step (observe 5 devices + command + tick) vs raw mj_step x{substeps}: "
          f"{n / full:,.0f} vs {n / raw:,.0f} control steps/s, cost ratio {full / raw:.2f} (N={n})")
    print(f"real-time factor: full rig step {simulated / full:.1f}x, raw mj_step {simulated / raw:.1f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5000)
