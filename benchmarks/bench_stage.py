"""Stage command round trip on the emulators, against a raw pty echo as the baseline.

Ours: one ``XyzSerialStage.read()`` (Zaber: three ``get pos`` requests, one per axis; GRBL: one ``?``
status report), through the driver, the pty and the emulator thread. Baseline: one line written
with pyserial to a pty whose other end echoes it back from a thread (the floor any serial command
pays on this machine). Ratio = ours / baseline per request. Then GRBL's line costs: a plain line,
a line that first resynchronises after a lost reply, and ``stop()`` of a running move, as ratios to
the plain line.

    .venv/bin/python benchmarks/bench_stage.py [--n 300]

Prints numbers and ratios; never fails.
"""

from __future__ import annotations

import argparse
import logging
import threading
import time

import serial

from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.drivers.xyz_stage.driver import XyzSerialStage
from handsdk.drivers.xyz_stage.grbl_client import GrblClient
from handsdk.interfaces.errors import DeviceTimeoutError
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


def grbl_line_costs(n: int) -> tuple[float, float, float]:
    """s per plain line (``G21 G90`` -> ``ok``), per line that first resynchronises after a lost
    reply (``$G`` barrier), and per ``stop()`` of a running move (feed hold + soft reset)."""
    emulator = GrblEmulator(line_time=0.0, boot_delay=0.0, hold_time=0.0)
    emulator.start()
    config = XyzSerialStageConfig(protocol="grbl", port=emulator.path, grbl_boot_timeout=0.3,
                                  reply_timeout=0.05)
    plain = resync = stop = 0.0
    with XyzSerialStage("stage", config) as stage:
        stage.activate()
        stage.home()
        client = stage.client
        assert isinstance(client, GrblClient)
        for _ in range(n):
            start = time.perf_counter()
            client.send_line("G21 G90")
            plain += time.perf_counter() - start
        rounds = max(1, n // 10)
        for _ in range(rounds):
            emulator.drop_replies(1)
            try:
                client.send_line("G21 G90")
            except DeviceTimeoutError:
                pass
            start = time.perf_counter()
            client.send_line("G21 G90")
            resync += time.perf_counter() - start
            stage.move_to([0.04, 0.0, 0.0], wait=False)
            start = time.perf_counter()
            stage.stop()
            stop += time.perf_counter() - start
            stage.move_to([0.0, 0.0, 0.0])
    emulator.close()
    return plain / n, resync / rounds, stop / rounds


def main() -> None:
    logging.getLogger("handsdk").setLevel(logging.ERROR)  # the resynchronisations are meant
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
    plain, resync, stop = grbl_line_costs(args.n)
    print(f"grbl line: plain {plain * 1e6:.0f} us, after a lost reply (with $G resync) "
          f"{resync * 1e6:.0f} us, ratio {resync / plain:.1f}; stop() of a running move "
          f"{stop * 1e3:.2f} ms = {stop / plain:.1f} plain lines (N={args.n}, {max(1, args.n // 10)} rounds)")


if __name__ == "__main__":
    main()
