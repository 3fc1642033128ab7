"""``handsdk emulate <device>``: run a device's firmware emulator standalone.

    handsdk emulate allegro --interface socketcan --channel vcan0          # until Ctrl-C
    handsdk emulate allegro --interface socketcan --channel vcan0 --drop 0.05 --duration 60

A virtual SocketCAN device works as a bench without hardware::

    sudo modprobe vcan && sudo ip link add dev vcan0 type vcan && sudo ip link set vcan0 up

(python-can's ``virtual`` interface only reaches buses in the same process.) The emulated hand is
backed by the MuJoCo world unless ``--plant static``. Other devices add
``handsdk/cli/_emulate_<device>.py`` with ``register_emulate(subparsers)``.
"""

from __future__ import annotations

import argparse
import logging
import time
from typing import Any

from handsdk.cli.check import add_can_arguments, device_plugins

logger = logging.getLogger(__name__)


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("emulate", help="run a device's firmware emulator standalone",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    devices = parser.add_subparsers(dest="device", required=True, metavar="DEVICE")
    p = devices.add_parser("allegro", help="Allegro Hand V4 firmware on a CAN bus")
    add_can_arguments(p, default_interface="socketcan")
    p.add_argument("--plant", choices=("world", "static"), default="world",
                   help="world: the MuJoCo scene takes the torques; static: the hand never moves")
    p.add_argument("--serial", default="EMU00001", help="8 ASCII characters for SERIAL")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=0.0, help="s to run (0 = until Ctrl-C)")
    for name, what in (("drop", "dropped"), ("duplicate", "duplicated"), ("late", "late"),
                       ("wrong-dlc", "wrong-DLC"), ("unknown-id", "unknown-id")):
        p.add_argument(f"--{name}", type=float, default=0.0, help=f"probability of {what} frames")
    p.add_argument("--over-temperature", action="store_true", help="raise the high-temperature bit")
    p.add_argument("--internal-fault", action="store_true", help="raise the internal-fault bit")
    p.set_defaults(handler=_run_allegro)
    for register_emulate in device_plugins("_emulate_", "register_emulate"):
        register_emulate(devices)


def _run_allegro(args: argparse.Namespace) -> int:
    from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, StaticPlant, world_plant

    plant = world_plant(args.seed) if args.plant == "world" else StaticPlant()
    emulator = AllegroCanEmulator(args.channel, args.interface, plant=plant, side=args.side,
                                  hand_id=args.hand_id, serial=args.serial,
                                  temperature_layout=args.temperature_layout, seed=args.seed)
    f = emulator.faults
    f.drop_probability, f.duplicate_probability, f.late_probability = args.drop, args.duplicate, args.late
    f.wrong_dlc_probability, f.unknown_id_probability = args.wrong_dlc, args.unknown_id
    f.over_temperature, f.internal_fault = args.over_temperature, args.internal_fault
    print(f"emulating an Allegro V4 {args.side} hand (id {args.hand_id}) on "
          f"{args.interface}:{args.channel}; Ctrl-C stops")
    start = time.monotonic()
    try:
        emulator.start()
        while args.duration <= 0 or time.monotonic() - start < args.duration:
            time.sleep(0.1)
    finally:
        emulator.close()
    print(f"{emulator.cycles} cycles, {emulator.torque_frames} torque frames received")
    return 0
