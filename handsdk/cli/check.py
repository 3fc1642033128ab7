"""``handsdk check <device>``: the conformance kit against real hardware, gently.

    handsdk check allegro --interface socketcan --channel can0                 # read-only checks
    handsdk check allegro --interface socketcan --channel can0 --allow-motion  # + small moves
    handsdk check allegro --interface pcan --channel PCAN_USBBUS1 --allow-motion --torque-scale 0.2

Without ``--allow-motion`` the hand is only connected and read (identity, joint state); with it,
each chosen joint moves a few hundredths of a radian towards the middle of its range, at a
fraction of the published torque limits. Exit status 0 when every check passes.

Other devices add their own check as a module ``handsdk/cli/_check_<device>.py`` defining
``register_check(subparsers)``; this module finds them, so nothing here changes.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from collections.abc import Callable
from typing import Any


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("check", help="run the conformance kit against a real device",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    devices = parser.add_subparsers(dest="device", required=True, metavar="DEVICE")
    _register_allegro(devices)
    for register_check in device_plugins("_check_", "register_check"):
        register_check(devices)


def device_plugins(prefix: str, function: str) -> list[Callable[[Any], None]]:
    """``function`` of every ``handsdk.cli.<prefix><device>`` module (for check and emulate)."""
    import handsdk.cli as package

    found = []
    for info in sorted(pkgutil.iter_modules(package.__path__), key=lambda m: m.name):
        if info.name.startswith(prefix):
            module = importlib.import_module(f"handsdk.cli.{info.name}")
            if hasattr(module, function):
                found.append(getattr(module, function))
    return found


def add_can_arguments(parser: argparse.ArgumentParser, default_interface: str) -> None:
    """The bus and hand options ``check allegro`` and ``emulate allegro`` share."""
    parser.add_argument("--interface", default=default_interface,
                        help="python-can interface: socketcan, pcan, kvaser, slcan, virtual ...")
    parser.add_argument("--channel", default="can0", help="can0 (SocketCAN), PCAN_USBBUS1 (PCAN) ...")
    parser.add_argument("--side", choices=("right", "left"), default="right")
    parser.add_argument("--hand-id", type=int, default=0, help="2-bit CAN hand id (default 0)")
    parser.add_argument("--temperature-layout", choices=("int32", "per_joint"), default="per_joint",
                        help="TEMPERATURE payload: int32 (LNX4/ROS4 firmware) or per_joint (ROS2)")


def _register_allegro(devices: Any) -> None:
    p = devices.add_parser("allegro", help="Allegro Hand V4 over CAN",
                           description="Conformance checks of an Allegro V4 hand over CAN.")
    add_can_arguments(p, default_interface="socketcan")
    p.add_argument("--allow-motion", action="store_true",
                   help="opt in to the small moves (the hand must have free space around it)")
    p.add_argument("--torque-scale", type=float, default=0.3,
                   help="fraction of the published per-joint PWM limits allowed (default 0.3)")
    p.add_argument("--amplitude", type=float, default=0.05, help="rad of each small move (default 0.05)")
    p.add_argument("--joints", default="index,thumb",
                   help="fingers to move: any of index,middle,ring,thumb (default index,thumb)")
    p.set_defaults(handler=_run_allegro)


def _run_allegro(args: argparse.Namespace) -> int:
    from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
    from handsdk.hands import allegro
    from handsdk.interfaces import HandsdkError
    from handsdk.testing.hand import check_hand

    fingers = [f.strip() for f in args.joints.split(",") if f.strip()]
    unknown = [f for f in fingers if f not in allegro.FINGERS]
    if unknown:
        print(f"unknown finger(s) {unknown}; choose from {allegro.FINGERS}")
        return 2
    joints = [4 * allegro.FINGERS.index(f) + j for f in fingers for j in range(4)]
    try:
        config = AllegroCanConfig(interface=args.interface, channel=args.channel, side=args.side,
                                  hand_id=args.hand_id, temperature_layout=args.temperature_layout,
                                  torque_scale=args.torque_scale)
    except ValueError as err:
        print(f"invalid option: {err}")
        return 2
    hand = AllegroCanHand("hand", config)

    def advance() -> None:
        for _ in range(3):  # about 10 ms of the hand's own 3 ms clock
            hand.wait_cycle(timeout=0.1)

    print(f"checking the Allegro hand on {args.interface}:{args.channel} (hand id {args.hand_id}); "
          + ("small moves ALLOWED" if args.allow_motion else "read-only (add --allow-motion to move)"))
    try:
        report = check_hand(hand, advance=advance, joints=joints, amplitude=args.amplitude,
                            allow_motion=args.allow_motion)
    except HandsdkError as err:
        print(f"error: {err}")
        return 1
    finally:
        hand.close()
    print(report)
    d = hand.diagnostics
    if d.info is not None:
        print(f"hand: serial {d.serial}, hardware {d.info.hardware_version:#06x}, firmware "
              f"{d.info.firmware_version:#06x}, {'left' if d.info.is_left else 'right'}, board "
              f"{d.info.temperature_c} C; {d.cycles} cycles, {d.protocol_errors} bad frames, "
              f"{d.unknown_frames} unknown ids")
    return 0 if report.passed else 1
