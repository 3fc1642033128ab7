"""``handsdk emulate uskin|xela|zaber|grbl``: run those emulators standalone (until Ctrl-C).

    handsdk emulate uskin --sensors 2 --rate-hz 1000       # prints the pty path to open
    handsdk emulate xela --port 5000 --model uSCuAH
    handsdk emulate zaber
    handsdk emulate grbl --no-homing
"""

from __future__ import annotations

import argparse
import time
from typing import Any


def register_emulate(devices: Any) -> None:
    for name, help_text in (("uskin", "a uSkin serial board on a pseudo-terminal"),
                            ("xela", "xela_server on 127.0.0.1"),
                            ("zaber", "Zaber ASCII devices 1-3 on a pseudo-terminal"),
                            ("grbl", "a GRBL 1.1 gantry on a pseudo-terminal")):
        p = devices.add_parser(name, help=help_text)
        p.add_argument("--duration-s", "--duration", type=float, default=0.0, help="s to run (0 = until Ctrl-C)")
        if name == "uskin":
            p.add_argument("--sensors", type=int, default=1, help="sensor ids 0..n-1")
            p.add_argument("--rate-hz", "--rate", type=float, default=1000.0, help="frames/s per sensor")
            p.add_argument("--noise-counts", "--noise", type=float, default=5.0, help="std of the counts' noise")
        elif name == "xela":
            p.add_argument("--port", type=int, default=5000)
            p.add_argument("--model", default="uSCuAH")
        elif name == "grbl":
            p.add_argument("--no-homing", action="store_true", help="$22=0: boot Idle, $H refused")
        p.set_defaults(handler=_run, emulated=name)


def _make(args: argparse.Namespace) -> tuple[Any, str]:
    if args.emulated == "uskin":
        from handsdk.sim.emulators.uskin_serial import UskinBoardEmulator, rest_counts

        board = UskinBoardEmulator({i: rest_counts(noise_counts=args.noise_counts, seed=i) for i in range(args.sensors)},
                                   rate_hz=args.rate_hz)
        return board, board.path
    if args.emulated == "xela":
        from handsdk.sim.emulators.xela_server import XelaServerEmulator

        server = XelaServerEmulator({1: args.model}, port=args.port)
        return server, server.url
    from handsdk.sim.emulators.xyz_stage import GrblEmulator, ZaberEmulator

    stage = ZaberEmulator() if args.emulated == "zaber" else GrblEmulator(homing_enabled=not args.no_homing)
    return stage, stage.path


def _run(args: argparse.Namespace) -> int:
    emulator, where = _make(args)
    emulator.start()
    print(f"emulating {args.emulated} at {where}; Ctrl-C stops", flush=True)
    start = time.monotonic()
    try:
        while args.duration_s <= 0 or time.monotonic() - start < args.duration_s:
            time.sleep(0.1)
    finally:
        emulator.close()
    return 0
