"""``handsdk devices``: list serial ports and what answers on them (:mod:`handsdk.drivers.discovery`),
and the Digit cameras.

    handsdk devices                         # every port, probed: uSkin board, Zaber, GRBL
    handsdk devices --no-probe              # list only
    handsdk devices --port /tmp/pty0        # also probe a port that is not enumerated (an emulator)

Ports are shown by their stable ``/dev/serial/by-id/...`` name where udev made one (it survives a
replug and a reordering of ``ttyUSB`` numbers; use it in rig configurations). Probing listens for
uSkin frames first (passive), then asks Zaber devices to answer (``/``), then looks for a Grbl
welcome line (opening resets an Arduino; if none comes, a 0x18 soft reset asks for one). Probing
sends bytes: do not run it while a stage is moving. Digit cameras are listed from sysfs with their
serial number, firmware revision and video node (nothing is sent to them).
"""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("devices", help="list serial ports and what answers on them",
                                   description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--no-probe", action="store_true", help="list ports without sending anything")
    parser.add_argument("--port", action="append", default=[], help="also probe this port or URL (repeatable)")
    parser.add_argument("--no-list", action="store_true", help="probe only the --port ones")
    parser.add_argument("--timeout-s", "--timeout", type=float, default=0.5, help="s to listen per probe")
    parser.add_argument("--sysfs", default="/sys", help="where to look for Digit cameras (default /sys)")
    parser.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from handsdk.drivers.digit.discovery import list_digits
    from handsdk.drivers.discovery import identify, list_ports

    ports = [] if args.no_list else list_ports()
    ports += [(url, "given with --port") for url in args.port]
    digits = [] if args.no_list else list_digits(args.sysfs)
    if not ports and not digits:
        print("no serial ports or Digit cameras found")
        return 0
    for name, description in ports:
        answer = "" if args.no_probe else f"  -> {identify(name, args.timeout_s)}"
        print(f"{name}  [{description}]{answer}")
    for digit in digits:  # video devices: listed from sysfs, nothing sent
        print(f"{digit.device}  [DIGIT serial {digit.serial}, firmware {digit.revision // 100}."
              f"{digit.revision % 100:02d}]")
    return 0
