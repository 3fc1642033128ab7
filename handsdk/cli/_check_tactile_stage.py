"""``handsdk check uskin|xela|stage``: the tactile and stage conformance kits on real devices.

    handsdk check uskin --port /dev/serial/by-id/usb-FTDI_... --sensor-id 0
    handsdk check xela --url ws://127.0.0.1:5000 --sensor 1 --model uSCuAH
    handsdk check stage --protocol zaber --port /dev/serial/by-id/usb-Zaber_... --allow-motion

The tactile checks only read and tare (keep the module unloaded). The stage checks home the stage
and move it by 2 mm inside its soft limits, so they need ``--allow-motion``.
"""

from __future__ import annotations

import argparse
from typing import Any

from handsdk.interfaces.errors import HandsdkError


def register_check(devices: Any) -> None:
    p = devices.add_parser("uskin", help="a uSkin module on the lab's serial board")
    p.add_argument("--port", required=True)
    p.add_argument("--sensor-id", type=int, default=0)
    p.add_argument("--layout", default="seed_fingertip_24")
    p.set_defaults(handler=_check_uskin)
    p = devices.add_parser("xela", help="a XELA module through xela_server")
    p.add_argument("--url", default="ws://127.0.0.1:5000")
    p.add_argument("--sensor", type=int, default=1)
    p.add_argument("--model", default="uSCuAH")
    p.set_defaults(handler=_check_xela)
    p = devices.add_parser("stage", help="a serial XYZ stage (Zaber ASCII or GRBL)")
    p.add_argument("--protocol", choices=("zaber", "grbl"), required=True)
    p.add_argument("--port", required=True)
    p.add_argument("--allow-motion", action="store_true", help="required: the checks home and move")
    p.set_defaults(handler=_check_stage)


def _report(run: Any) -> int:
    try:
        names = run()
    except (AssertionError, HandsdkError) as err:
        print(f"FAILED {err}")
        return 1
    for name in names:
        print(f"ok  {name}")
    return 0


def _check_uskin(args: argparse.Namespace) -> int:
    from handsdk.drivers.uskin_serial.config import UskinSerialConfig
    from handsdk.drivers.uskin_serial.driver import UskinSerialTactileArray
    from handsdk.testing.tactile import check_tactile_array

    config = UskinSerialConfig(port=args.port, sensor_id=args.sensor_id, layout=args.layout)
    return _report(lambda: check_tactile_array(lambda: UskinSerialTactileArray("uskin", config)))


def _check_xela(args: argparse.Namespace) -> int:
    from handsdk.drivers.xela_ws.config import XelaWsConfig
    from handsdk.drivers.xela_ws.driver import XelaWsTactileArray
    from handsdk.testing.tactile import check_tactile_array

    config = XelaWsConfig(url=args.url, sensor=args.sensor, model=args.model)
    return _report(lambda: check_tactile_array(lambda: XelaWsTactileArray("xela", config)))


def _check_stage(args: argparse.Namespace) -> int:
    if not args.allow_motion:
        print("the stage checks home and move the stage; clear its travel and pass --allow-motion")
        return 2
    from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
    from handsdk.drivers.xyz_stage.driver import XyzSerialStage
    from handsdk.testing.stage import check_stage

    config = XyzSerialStageConfig(protocol=args.protocol, port=args.port)
    return _report(lambda: check_stage(lambda: XyzSerialStage("stage", config)))
