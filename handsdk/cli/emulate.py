"""``handsdk emulate <device>``: run a device's firmware emulator standalone.

    handsdk emulate allegro --interface socketcan --channel vcan0          # until Ctrl-C
    handsdk emulate allegro --interface socketcan --channel vcan0 --drop 0.05 --duration-s 60

A virtual SocketCAN device works as a bench without hardware::

    sudo modprobe vcan && sudo ip link add dev vcan0 type vcan && sudo ip link set vcan0 up

(python-can's ``virtual`` interface only reaches buses in the same process.) The emulated hand is
backed by the MuJoCo world unless ``--plant static``. The tactile and stage emulators are in
``_emulate_tactile_stage.py``.
"""

from __future__ import annotations

import argparse
import logging
import time
from typing import Any

from handsdk.cli._emulate_digit import register_emulate_digit
from handsdk.cli._emulate_tactile_stage import register_emulate
from handsdk.cli._emulate_twendy import register_emulate_twendy

logger = logging.getLogger(__name__)


def add_can_arguments(parser: argparse.ArgumentParser, default_interface: str) -> None:
    """The bus and hand options of the emulated Allegro."""
    parser.add_argument("--interface", default=default_interface,
                        help="python-can interface: socketcan, pcan, kvaser, slcan, virtual ...")
    parser.add_argument("--channel", default="can0", help="can0 (SocketCAN), PCAN_USBBUS1 (PCAN) ...")
    parser.add_argument("--side", choices=("right", "left"), default="right")
    parser.add_argument("--hand-id", type=int, default=0, help="2-bit CAN hand id (default 0)")
    parser.add_argument("--temperature-layout", choices=("int32", "per_joint"), default="per_joint",
                        help="TEMPERATURE payload: int32 (LNX4/ROS4 firmware) or per_joint (ROS2)")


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
    p.add_argument("--duration-s", "--duration", type=float, default=0.0, help="s to run (0 = until Ctrl-C)")
    for name, what in (("drop", "dropped"), ("duplicate", "duplicated"), ("late", "late"),
                       ("wrong-dlc", "wrong-DLC"), ("unknown-id", "unknown-id")):
        p.add_argument(f"--{name}", type=float, default=0.0, help=f"probability of {what} frames")
    p.add_argument("--over-temperature", action="store_true", help="raise the high-temperature bit")
    p.add_argument("--internal-fault", action="store_true", help="raise the internal-fault bit")
    p.set_defaults(handler=_run_allegro)
    register_emulate(devices)
    register_emulate_twendy(devices)
    register_emulate_digit(devices)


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
        while args.duration_s <= 0 or time.monotonic() - start < args.duration_s:
            time.sleep(0.1)
    finally:
        emulator.close()
    print(f"{emulator.cycles} cycles, {emulator.torque_frames} torque frames received")
    return 0
