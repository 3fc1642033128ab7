"""``handsdk check ROLE.BACKEND``: the conformance kit against a device, gently.

    handsdk check hand.allegro_can --rig my_rig.json                  # read-only checks
    handsdk check hand.allegro_can --rig my_rig.json --allow-motion   # + small moves
    handsdk check hand.allegro_can interface=pcan channel=PCAN_USBBUS1 torque_scale=0.2 --allow-motion
    handsdk check tactile.uskin_serial port=/dev/serial/by-id/usb-FTDI_... sensor_id=0
    handsdk check tactile.xela_ws --rig my_rig.json --device index
    handsdk check stage.xyz_stage protocol=zaber port=/dev/serial/by-id/usb-Zaber_... --allow-motion
    handsdk check camera.digit serial=D20396                        # keep the gel untouched

Any registered backend (``handsdk.backends``: the built-ins and those that join through the
``handsdk.backends`` entry points) is built through the registry, from its section of the rig
file (``--rig``, passed on unchanged) and the ``KEY=VALUE`` settings after it (JSON values, or
text), validated by the backend's own configuration model. ``allegro``, ``uskin``, ``xela``,
``stage`` and ``digit`` are short for the built-in hardware backends.

Hands: without ``--allow-motion`` the hand is only connected and read (identity, joint state);
with it, each chosen joint moves a few hundredths of a radian towards the middle of its range.
Tactile arrays and F/T sensors are only read and tared (keep them unloaded). Stages are homed and
moved by 2 mm inside their soft limits, so they need ``--allow-motion``. Exit status 0 when every
check passes, 1 when one fails, 2 for a bad option or configuration.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from handsdk.interfaces.errors import ConfigurationError, HandsdkError

SHORT_NAMES = {"allegro": "hand.allegro_can", "uskin": "tactile.uskin_serial", "xela": "tactile.xela_ws",
               "stage": "stage.xyz_stage", "digit": "camera.digit"}
SINGLE_ROLES = ("hand", "stage")


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check", help="run the conformance kit against a real device",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("target", metavar="ROLE.BACKEND",
                   help=f"a registered backend, e.g. hand.allegro_can (short: {', '.join(SHORT_NAMES)})")
    p.add_argument("settings", nargs="*", metavar="KEY=VALUE", type=_setting,
                   help="the backend's settings, over the rig file's, right after ROLE.BACKEND (e.g."
                        " port=/dev/ttyUSB0 sensor_id=1)")
    p.add_argument("--rig", type=Path, default=None, metavar="FILE", help="rig configuration JSON holding the device")
    p.add_argument("--device", default=None, metavar="NAME",
                   help="which of the rig's devices of that role (tactile, force_torque: e.g. index)")
    p.add_argument("--allow-motion", action="store_true",
                   help="opt in to the moves (hands: small joint moves; stages: homing and 2 mm moves)")
    p.add_argument("--amplitude-rad", "--amplitude", type=float, default=0.05,
                   help="hands: rad of each small move (default 0.05)")
    p.add_argument("--joints", default="index,thumb",
                   help="hands: the joints to move, by name or name prefix (default index,thumb)")
    p.set_defaults(handler=run)


def _setting(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def device_config(target: str, settings: dict[str, Any], rig: Path | None = None,
                  device: str | None = None) -> tuple[str, str, Any, Any]:
    """(role, name, the backend's validated config, the rig's config) for ``ROLE.BACKEND``: its
    section of the rig file with ``settings`` over it, or ``settings`` alone.

    Raises:
        ConfigurationError: an unknown role or backend, a setting the backend refuses, no such
            device in the rig file.
    """
    from handsdk.backends import backend_class
    from handsdk.config import ROLES_NAMED, parse_rig_config, read_rig_file

    role, dot, backend = SHORT_NAMES.get(target, target).partition(".")
    if not dot or role not in (*SINGLE_ROLES, *ROLES_NAMED):
        raise ConfigurationError(f"expected ROLE.BACKEND with ROLE one of {', '.join((*SINGLE_ROLES, *ROLES_NAMED))},"
                                 f" got {target!r}")
    backend_class(role, backend)  # unknown backends fail here, listing the known ones
    data: dict[str, Any] = read_rig_file(rig) if rig is not None else {"name": "check"}
    section: dict[str, Any]
    if role in SINGLE_ROLES:
        section = data.setdefault(role, {})
    else:
        name = device or (next(iter(data.get(role, {})), None) if rig is not None else None) or backend
        section = data.setdefault(role, {}).setdefault(name, {})
    if rig is None:
        section["backend"] = backend
    section.update(settings)
    config = parse_rig_config(data)
    name, found = config.find_device(role, backend, None if role in SINGLE_ROLES else device)
    return role, name, found, config


class _Devices:
    """Builds the device afresh for each check (as a rig builds it), and lets time pass on the
    newest one: a simulated world steps one control period, a hand with a clock of its own waits
    three of its cycles (the Allegro's 3 ms), anything else sleeps one control period."""

    def __init__(self, role: str, name: str, config: Any, rig_config: Any) -> None:
        self.role, self.name, self.config, self.rig_config = role, name, config, rig_config
        self.resources: Any = None
        self.device: Any = None

    def make(self) -> Any:
        from handsdk.backends import RigResources, build_device

        self.resources = RigResources(config=self.rig_config)
        self.device = build_device(self.role, self.name, self.config, self.rig_config, self.resources)
        return self.device

    def advance(self) -> None:
        period = self.rig_config.control_period
        if self.resources is not None and self.resources.timebase is not None:
            self.resources.timebase.tick(period)
        elif hasattr(self.device, "wait_cycle"):
            for _ in range(3):
                self.device.wait_cycle(timeout=0.1)
        else:
            time.sleep(period)


def run(args: argparse.Namespace) -> int:
    role, name, config, rig_config = device_config(args.target, dict(args.settings), args.rig, args.device)
    devices = _Devices(role, name, config, rig_config)
    print(f"checking {role}.{config.backend} {name!r}" + (" (moves ALLOWED)" if args.allow_motion else ""))
    if role == "hand":
        return _check_hand(devices, args)
    if role == "stage" and not args.allow_motion:
        print("the stage checks home and move the stage; clear its travel and pass --allow-motion")
        return 2
    kit = _kit(role)
    try:
        names = kit(devices.make, devices.advance)
    except (AssertionError, HandsdkError) as err:
        print(f"FAILED {err}")
        return 1
    for check in names:
        print(f"ok  {check}")
    return 0


def _kit(role: str) -> Callable[[Callable[[], Any], Callable[[], None]], list[str]]:
    if role == "tactile":
        from handsdk.testing.tactile import check_tactile_array

        return check_tactile_array
    if role == "force_torque":
        from handsdk.testing.force_torque import check_force_torque

        return check_force_torque
    if role == "stage":
        from handsdk.testing.stage import check_stage

        return check_stage
    if role == "camera":
        from handsdk.testing.camera import check_camera

        return check_camera
    raise ConfigurationError(f"no conformance kit for {role} devices yet")


def _check_hand(devices: _Devices, args: argparse.Namespace) -> int:
    from handsdk.testing.hand import check_hand

    hand = devices.make()
    prefixes = [p.strip() for p in args.joints.split(",") if p.strip()]
    joints = [i for i, joint in enumerate(hand.spec.joint_names) if any(joint.startswith(p) for p in prefixes)]
    if not joints:
        raise ConfigurationError(f"--joints {args.joints}: no joint of {hand.spec.name} starts so;"
                                 f" its joints: {', '.join(hand.spec.joint_names)}")
    try:
        report = check_hand(hand, advance=devices.advance, joints=joints,
                            amplitude=args.amplitude_rad, allow_motion=args.allow_motion)
    except HandsdkError as err:
        print(f"error: {err}")
        return 1
    finally:
        hand.close()
    print(report)
    diagnostics = getattr(hand, "diagnostics", None)
    if dataclasses.is_dataclass(diagnostics) and not isinstance(diagnostics, type):
        plain = {k: v for k, v in dataclasses.asdict(diagnostics).items() if isinstance(v, (str, int, float))}
        print("diagnostics: " + ", ".join(f"{k} {v}" for k, v in plain.items()))
    return 0 if report.passed else 1
