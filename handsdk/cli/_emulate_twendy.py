"""``handsdk emulate twendy``: a twendy-bridge controller backed by the MuJoCo TWENDY-ONE.

    handsdk emulate twendy --port 50420                      # until Ctrl-C
    handsdk emulate twendy --drop 0.05 --late 0.05 --duration-s 30
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from handsdk.drivers.twendy_bridge.protocol import DEFAULT_PORT


def register_emulate_twendy(devices: Any) -> None:
    p = devices.add_parser("twendy", help="a twendy-bridge controller (UDP) over the MuJoCo TWENDY-ONE")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on")
    p.add_argument("--port", type=int, default=DEFAULT_PORT)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--watchdog-s", type=float, default=0.2, help="host silence that stops the servo")
    p.add_argument("--duration-s", type=float, default=0.0, help="s to run (0 = until Ctrl-C)")
    for name, what in (("drop", "dropped"), ("late", "late (out of order)"), ("garbage", "garbled")):
        p.add_argument(f"--{name}", type=float, default=0.0, help=f"probability of {what} STATE datagrams")
    p.add_argument("--over-limit", action="store_true", help="report OVER_LIMIT and stop the servo")
    p.set_defaults(handler=_run_twendy)


def _run_twendy(args: argparse.Namespace) -> int:
    from handsdk.sim.emulators.twendy_bridge import TwendyBridgeEmulator

    emulator = TwendyBridgeEmulator(args.host, args.port, watchdog_s=args.watchdog_s, seed=args.seed)
    f = emulator.faults
    f.drop_probability, f.late_probability, f.garbage_probability = args.drop, args.late, args.garbage
    f.over_limit = args.over_limit
    host, port = emulator.address
    print(f"emulating a twendy-bridge v1 controller on udp://{host}:{port}; Ctrl-C stops", flush=True)
    start = time.monotonic()
    try:
        emulator.start()
        while args.duration_s <= 0 or time.monotonic() - start < args.duration_s:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    finally:
        emulator.close()
    print(f"{emulator.states_sent} states sent, {emulator.commands} commands applied, {emulator.refused} refused")
    return 0
