"""Allegro CAN driver against its emulator on python-can's virtual bus.

1. At 333 Hz (3 ms): the control period's jitter, measured on the driver's cycle completions,
   against the emulator's own send schedule as the baseline (the driver cannot be steadier than
   the clock it follows), and the control thread's share of one core.
2. The highest cycle rate the driver sustains, the emulator answering in lockstep (next cycle as
   soon as the four torques arrive), as a ratio to the rate the CAN bus itself allows at 1 Mbit/s
   with 8 frames a cycle: 1e6 / (8 x 135 bits worst case) = 926 Hz (reference/allegro.md §5.2).

    .venv/bin/python benchmarks/bench_allegro_can.py [--seconds 10] [--cycles 5000]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.hands import allegro
from handsdk.interfaces import DeviceFaultError, JointTarget
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, StaticPlant, world_plant

WORST_CASE_FRAME_BITS = 135  # §5.1: 8-byte standard frame, worst-case stuffing
BUS_LIMITED_HZ = 1e6 / (8 * WORST_CASE_FRAME_BITS)


def jitter(times: np.ndarray, period: float) -> tuple[float, float, float]:
    dev = np.abs(np.diff(times) - period) * 1e3
    return float(np.percentile(dev, 50)), float(np.percentile(dev, 99)), float(dev.max())


def realtime(seconds: float, gravity: bool, plant_name: str) -> None:
    plant = world_plant() if plant_name == "world" else StaticPlant()
    emulator = AllegroCanEmulator(channel="bench-rt", plant=plant).start()
    cfg = AllegroCanConfig(interface="virtual", channel="bench-rt", gravity_compensation=gravity)
    with AllegroCanHand("hand", cfg) as hand:
        hand.activate()
        q0 = np.array(hand.read().positions)
        d0 = hand.diagnostics
        cpu0, wall0, n0 = d0.cpu_seconds, d0.wall_seconds, d0.cycles
        start = time.monotonic()
        k = 0
        while time.monotonic() - start < seconds:  # an application commanding at 100 Hz
            q = q0.copy()
            q[1] += 0.1 * np.sin(2 * np.pi * 0.5 * k * 0.01)
            try:
                hand.command(JointTarget(q))
            except DeviceFaultError as err:  # a starved emulator trips the watchdog: say so
                print(f"  stopped after {time.monotonic() - start:.1f} s: {err} "
                      f"(load average {os.getloadavg()[0]:.2f}); numbers below cover the run so far")
                break
            k += 1
            time.sleep(0.01)
        d = hand.diagnostics
        cycles = d.cycles - n0
        share = (d.cpu_seconds - cpu0) / (d.wall_seconds - wall0)
        ours = jitter(hand.cycle_times()[-cycles:], cfg.period)
    emulator.close()
    ticks = np.array(emulator.tick_times)
    source = jitter(ticks[-cycles:], cfg.period)
    done = hand.cycle_times()[-cycles:]
    # Latency: from the emulator starting a cycle to the driver having sent its torques.
    sent_at = ticks[np.clip(np.searchsorted(ticks, done) - 1, 0, ticks.size - 1)]
    latency = (done - sent_at) * 1e3
    print(f"333 Hz, {plant_name} plant, gravity compensation {'on' if gravity else 'off'} (N={cycles} cycles):")
    print(f"  period jitter p50/p99/max: driver {ours[0]:.3f}/{ours[1]:.3f}/{ours[2]:.3f} ms vs "
          f"emulator clock {source[0]:.3f}/{source[1]:.3f}/{source[2]:.3f} ms, p99 ratio "
          f"{ours[1] / max(source[1], 1e-9):.2f} (goal p99 <= 0.5 ms)")
    print(f"  latency emulator cycle -> torques sent p50/p99/max: {np.percentile(latency, 50):.3f}/"
          f"{np.percentile(latency, 99):.3f}/{latency.max():.3f} ms")
    print(f"  control thread CPU: {share * 100:.1f}% of a core (goal < 15%); load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")


def max_rate(cycles: int, gravity: bool) -> None:
    emulator = AllegroCanEmulator(channel="bench-max", plant=StaticPlant())
    emulator.start()
    cfg = AllegroCanConfig(interface="virtual", channel="bench-max", gravity_compensation=gravity,
                           command_timeout_s=1e9)
    with AllegroCanHand("hand", cfg) as hand:
        hand.activate()
        emulator.stop()
        hand.command(JointTarget(allegro.HOME))
        emulator.run_lockstep(200)  # warm-up
        cpu0 = hand.diagnostics.cpu_seconds
        elapsed = emulator.run_lockstep(cycles)
        per_cycle = (hand.diagnostics.cpu_seconds - cpu0) / cycles
    emulator.close()
    rate = cycles / elapsed
    print(f"max cycle rate, gravity compensation {'on' if gravity else 'off'}: driver+emulator "
          f"{rate:.0f} Hz vs CAN bus limit {BUS_LIMITED_HZ:.0f} Hz (8 frames x {WORST_CASE_FRAME_BITS} bits "
          f"at 1 Mbit/s), ratio {rate / BUS_LIMITED_HZ:.2f} (N={cycles}; lockstep includes the emulator's "
          f"own Python work, so the driver alone is faster)")
    print(f"  control thread CPU per cycle: {per_cycle * 1e6:.0f} us = {per_cycle / 0.003 * 100:.1f}% "
          f"of a core at 333 Hz (includes python-can virtual-bus copies)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--cycles", type=int, default=5000)
    args = parser.parse_args()
    realtime(args.seconds, gravity=False, plant_name="world")
    realtime(args.seconds, gravity=True, plant_name="world")
    max_rate(args.cycles, gravity=False)
    max_rate(args.cycles, gravity=True)


if __name__ == "__main__":
    main()
