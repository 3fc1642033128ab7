"""Control steps per second of the full sim rig vs raw ``mujoco.mj_step`` on the same model.

Two rig numbers: ``rig.tick()`` alone (the physics with the rig's stage, PD and sensors in the
model), and the full step a skill loop makes every 10 ms: ``rig.observe()`` (hand, two tactile
arrays, two F/T sensors, with every sensor effect on), ``rig.hand.command()`` through the safety
layer, and ``rig.tick()``. The baseline steps the same compiled model from the same grasped state by
the same number of physics steps, with nothing else. Both run in this process, in interleaved blocks
of 100 (so a busy machine slows both alike), on one core. Each ratio is given in wall time and in
this process's CPU time (``time.process_time``), which a shared machine's other work disturbs less.

    python benchmarks/bench_sim_rig.py [N]
    python benchmarks/bench_sim_rig.py --save-trajectory before.npz     # then change the rig loop, and
    python benchmarks/bench_sim_rig.py --check-trajectory before.npz    # IDENTICAL, or what differs

The trajectory options record a twist-like motion from an off-centre grasp (the physics state and
every observed sample, every sensor effect on) and compare it bit for bit: work on the rig loop
must leave the physics and the samples exactly as they were.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

import mujoco
import numpy as np

from handsdk.config import seed_rig_config
from handsdk.control.interpolation import interpolate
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
        raw, tick, full = np.zeros(2), np.zeros(2), np.zeros(2)  # (wall, CPU) s
        block = 100
        for _ in range(n // block):
            t0 = _now()
            for _ in range(block):
                mujoco.mj_step(model, data, nstep=substeps)
            t1 = _now()
            for _ in range(block):
                rig.tick()
            t2 = _now()
            for _ in range(block):
                rig.observe()
                rig.hand.command(target)
                rig.tick()
            t3 = _now()
            raw, tick, full = raw + t1 - t0, tick + t2 - t1, full + t3 - t2
        n = (n // block) * block
        assert not world.is_dropped()

    simulated = n * rig.period
    (wall_raw, cpu_raw), (wall_tick, cpu_tick), (wall_full, cpu_full) = raw, tick, full
    print(f"rig.tick vs raw mj_step x{substeps}: {n / wall_tick:,.0f} vs {n / wall_raw:,.0f} control steps/s, "
          f"cost ratio {wall_tick / wall_raw:.2f} (CPU time {cpu_tick / cpu_raw:.2f}) (N={n})")
    print(f"rig step (observe 5 devices + command + tick) vs raw mj_step x{substeps}: "
          f"{n / wall_full:,.0f} vs {n / wall_raw:,.0f} control steps/s, cost ratio {wall_full / wall_raw:.2f} "
          f"(CPU time {cpu_full / cpu_raw:.2f}; goal <= 1.3, 1.1) (N={n})")
    print(f"real-time factor: full rig step {simulated / wall_full:.1f}x, raw mj_step {simulated / wall_raw:.1f}x;"
          f" load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


def _now() -> np.ndarray:
    return np.array([time.perf_counter(), time.process_time()])


def trajectory(n: int = 400) -> dict[str, np.ndarray]:
    """Physics state and every observed sample over ``n`` control steps of a twist-like motion."""
    postures = load_postures("sphere_40")
    rows: dict[str, list[np.ndarray]] = {}

    def keep(**values: object) -> None:
        for key, value in values.items():
            rows.setdefault(key, []).append(np.array(value))

    with Rig.from_config(seed_rig_config()) as rig:
        world = world_of(rig)
        start = place_and_grasp(rig, postures, (0.001, -0.0005, 0.0))
        goal = postures.goal(-1.0)
        for k in range(n):
            obs = rig.observe()
            sent = rig.hand.command(JointTarget(interpolate(start, goal, k / (0.75 * n))))
            rig.tick()
            keep(time=obs.time, qpos=world.data.qpos, qvel=world.data.qvel, sent=sent.positions,
                 positions=obs.hand.positions, velocities=obs.hand.velocities, torques=obs.hand.torques)
            for name, frame in obs.tactile.items():
                keep(**{f"{name}_counts": frame.counts, f"{name}_forces": frame.forces})
            for name, wrench in obs.wrenches.items():
                keep(**{f"{name}_wrench": wrench.vector})
    return {key: np.stack(values) for key, values in rows.items()}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=5000, help="control steps of each kind")
    parser.add_argument("--save-trajectory", metavar="FILE", help="record the trajectory to FILE (.npz)")
    parser.add_argument("--check-trajectory", metavar="FILE", help="compare the trajectory to FILE's")
    args = parser.parse_args()
    if args.save_trajectory:
        np.savez(args.save_trajectory, **trajectory())
    elif args.check_trajectory:
        reference, now = np.load(args.check_trajectory), trajectory()
        differ = sorted(k for k in set(reference.files) | set(now) if k not in reference.files or k not in now
                        or not np.array_equal(reference[k], now[k]))
        print("IDENTICAL" if not differ else f"DIFFERENT: {', '.join(differ)}")
    else:
        main(args.n)
