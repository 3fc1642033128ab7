"""TWENDY-ONE benchmarks: the world with skin against real time, and the bridge's 100 Hz loop.

1. Real-time factor: simulated seconds per wall (and per CPU) second of the TWENDY-ONE rig with
   its 241 skin sensors and four F/T sensors, while interpolation control regrasps a 40 mm
   sphere: every 10 ms ``rig.observe()`` (hand, skin, F/T), ``rig.hand.command()`` and
   ``rig.tick()``. Single-threaded (MuJoCo steps on one core). The goal is >= 20x.
2. The twendy-bridge driver's control loop at 100 Hz against the emulator in another process:
   read, command, sleep to the next period. Jitter = each period's departure from 10 ms (std,
   99th percentile, worst); CPU share = this process's CPU time (driver, its receive thread)
   over wall time.

    python benchmarks/bench_twendy.py [--sim-seconds 20] [--loop-seconds 10] [--timestep 0.001]
"""

from __future__ import annotations

import argparse
import socket
import subprocess
import sys
import time

import numpy as np

from handsdk.drivers.twendy_bridge import TwendyBridgeConfig, TwendyBridgeHand
from handsdk.interfaces import JointTarget
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks.twendy_regrasp import interpolation, regrasp_postures, regrasp_rig, run_regrasp_trial


def real_time_factor(sim_seconds: float, timestep: float) -> tuple[float, float, int]:
    postures = regrasp_postures("sphere", 0.04)
    obj = ObjectConfig(shape="sphere", size=0.04, mass=0.02)
    with regrasp_rig(obj, timestep=timestep) as rig:
        world = rig.hand.world  # type: ignore[attr-defined]
        simulated = 0.0
        trials = 0
        wall0, cpu0 = time.perf_counter(), time.process_time()
        while simulated < sim_seconds:
            run_regrasp_trial(rig, postures, (0.0, 0.0, 0.0), interpolation)
            simulated += world.time  # each trial's reset starts the world's clock at 0
            trials += 1
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return simulated / wall, simulated / cpu, trials


def bridge_loop(seconds: float) -> dict[str, float]:
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    emulator = subprocess.Popen([sys.executable, "-c", "from handsdk.cli import main; main()", "emulate", "twendy",
                                 "--port", str(port), "--duration-s", str(seconds + 30)],
                                stdout=subprocess.PIPE, text=True)
    try:
        emulator.stdout.readline()  # type: ignore[union-attr]
        hand = TwendyBridgeHand("hand", TwendyBridgeConfig(port=port, connect_timeout_s=10.0))
        with hand:
            hand.activate()
            start = np.array(hand.read().positions)
            period, n = 0.01, int(seconds / 0.01)
            stamps = np.empty(n)
            wall0, cpu0 = time.perf_counter(), time.process_time()
            next_tick = wall0
            for k in range(n):
                stamps[k] = time.perf_counter()
                state = hand.read()
                target = start.copy()
                target[1] += 0.2 * np.sin(2 * np.pi * 0.5 * k * period)
                hand.command(JointTarget(target))
                _ = state.joint_angles
                next_tick += period
                delay = next_tick - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
            wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
            counters = hand.link.counters
    finally:
        emulator.terminate()
        emulator.wait(timeout=10)
    error = np.diff(stamps) - period
    return {"periods": float(n - 1), "jitter_std_ms": float(np.std(error) * 1e3),
            "jitter_p99_ms": float(np.percentile(np.abs(error), 99) * 1e3),
            "jitter_max_ms": float(np.max(np.abs(error)) * 1e3), "cpu_share": cpu / wall,
            "states": float(counters.states), "late": float(counters.late), "bad": float(counters.bad)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sim-seconds", type=float, default=20.0)
    parser.add_argument("--loop-seconds", type=float, default=10.0)
    parser.add_argument("--timestep", type=float, default=0.002, help="physics step, s (the world's default)")
    args = parser.parse_args()
    wall_factor, cpu_factor, trials = real_time_factor(args.sim_seconds, args.timestep)
    print(f"TWENDY-ONE world with skin ({trials} regrasp trials, timestep {args.timestep * 1e3:g} ms): "
          f"{wall_factor:.1f}x real time per wall second, {cpu_factor:.1f}x per CPU second (goal >= 20x)")
    loop = bridge_loop(args.loop_seconds)
    print(f"twendy-bridge loop at 100 Hz over {loop['periods']:.0f} periods: jitter std {loop['jitter_std_ms']:.3f} ms, "
          f"p99 {loop['jitter_p99_ms']:.3f} ms, max {loop['jitter_max_ms']:.3f} ms; "
          f"CPU share {loop['cpu_share'] * 100:.1f}% of one core; "
          f"{loop['states']:.0f} states, {loop['late']:.0f} late, {loop['bad']:.0f} bad")


if __name__ == "__main__":
    main()
