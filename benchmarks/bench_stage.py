"""Stage command round trip on the emulators, against a raw pty echo as the baseline.

Ours: one ``XyzSerialStage.read()`` (Zaber: three ``get pos`` requests, one per axis; GRBL: one ``?``
status report), through the driver, the pty and the emulator thread. Baseline: one line written
with pyserial to a pty whose other end echoes it back from a thread (the floor any serial command
pays on this machine). Ratio = ours / baseline per request.

    .venv/bin/python benchmarks/bench_stage.py [--n 300]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import threading
import time

import serial

from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.drivers.xyz_stage.driver import XyzSerialStage
from handsdk.sim.emulators._pty import PtyDevice
from handsdk.sim.emulators.xyz_stage import GrblEmulator, ZaberEmulator


def echo_round_trip(n: int) -> float:
    device = PtyDevice("ttyECHO0")
    stop = threading.Event()

    def echo() -> None:
        while not stop.is_set():
            data = device.read(0.01)
            if data:
                device.write(data)

    thread = threading.Thread(target=echo, daemon=True)
    thread.start()
    port = serial.serial_for_url(device.path, baudrate=115200, timeout=1.0)
    start = time.perf_counter()
    for _ in range(n):
        port.write(b"/1 1 get pos\n")
        port.readline()
    elapsed = (time.perf_counter() - start) / n
    port.close()
    stop.set()
    thread.join()
    device.close()
    return elapsed


def stage_round_trip(protocol: str, n: int) -> tuple[float, int]:
    emulator = ZaberEmulator() if protocol == "zaber" else GrblEmulator(line_time=0.0)
    emulator.start()
    config = XyzSerialStageConfig(protocol=protocol, port=emulator.path, grbl_boot_timeout=0.3)
    requests = 3 if protocol == "zaber" else 1
    with XyzSerialStage("stage", config) as stage:
        stage.read()
        start = time.perf_counter()
        for _ in range(n):
            stage.read()
        elapsed = (time.perf_counter() - start) / n
    emulator.close()
    return elapsed, requests


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=300)
    args = parser.parse_args()
    baseline = echo_round_trip(args.n)
    print(f"raw pty echo round trip (baseline): {baseline * 1e6:.0f} us (N={args.n})")
    for protocol in ("zaber", "grbl"):
        elapsed, requests = stage_round_trip(protocol, args.n)
        per_request = elapsed / requests
        print(f"stage.read() {protocol} vs raw pty echo: {per_request * 1e6:.0f} vs {baseline * 1e6:.0f} us "
              f"per request ({requests} per read, {elapsed * 1e3:.2f} ms per read), "
              f"ratio {per_request / baseline:.1f} (N={args.n})")


if __name__ == "__main__":
    main()
