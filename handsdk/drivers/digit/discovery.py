"""Finding Digits by serial number, from sysfs (Linux).

``digit-interface`` asks udev (pyudev) for ``video4linux`` devices whose ``ID_MODEL`` is ``DIGIT``
and reports ``ID_SERIAL_SHORT`` and ``ID_REVISION`` (``reference/tactile.md`` §1.1). udev takes
those from the USB device descriptor, which sysfs shows directly: the video node's USB device has
``idVendor`` ``2833`` and ``idProduct`` ``0209`` (the DIGIT's runtime IDs, ``50-DIGIT.rules``),
``product`` ``DIGIT``, ``serial`` (``D20396``) and ``bcdDevice`` (``0200`` = firmware 2.00 =
revision 200). Reading them here needs no libudev, works in containers without a udev
database, and is tested against a sysfs tree built in a temporary folder.

A Digit exposes one capture node per USB video interface; the one to open is the node whose
``index`` is 0 (the others carry metadata).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from handsdk.interfaces.errors import DeviceNotFoundError

DIGIT_USB_ID = ("2833", "0209")  # vendor, product (50-DIGIT.rules)
DIGIT_PRODUCT = "DIGIT"


@dataclass(frozen=True)
class DigitInfo:
    """One Digit on this machine.

    Attributes:
        serial: printed on its back (``D20396``).
        revision: firmware as udev's ``ID_REVISION`` (200 = 2.00); per-LED intensity needs >= 200.
        device: the capture node (``/dev/video2``).
        manufacturer, product: the USB descriptor's strings.
    """

    serial: str
    revision: int
    device: str
    manufacturer: str
    product: str


def _read(path: Path) -> str:
    try:
        return path.read_text().strip()
    except OSError:
        return ""


def _usb_device(video: Path) -> Path | None:
    """The USB device (the folder with idVendor) above a video4linux class entry."""
    here = (video / "device").resolve()
    for folder in (here, *here.parents):
        if (folder / "idVendor").exists():
            return folder
        if folder == folder.parent:
            break
    return None


def list_digits(sysfs: str | os.PathLike[str] = "/sys", dev: str = "/dev") -> list[DigitInfo]:
    """Every Digit whose capture node sysfs lists, by serial number."""
    found: dict[str, DigitInfo] = {}
    classdir = Path(sysfs) / "class" / "video4linux"
    if not classdir.is_dir():
        return []
    for video in sorted(classdir.iterdir(), key=lambda p: (len(p.name), p.name)):
        if _read(video / "index") not in ("", "0"):
            continue
        usb = _usb_device(video)
        if usb is None:
            continue
        ids = (_read(usb / "idVendor").lower(), _read(usb / "idProduct").lower())
        product = _read(usb / "product")
        if ids != DIGIT_USB_ID and product != DIGIT_PRODUCT:
            continue
        serial = _read(usb / "serial")
        bcd = _read(usb / "bcdDevice")
        revision = int(bcd) if bcd.isascii() and bcd.isdigit() else 0  # "0200" -> 200, as udev's ID_REVISION
        if serial and serial not in found:
            found[serial] = DigitInfo(serial, revision, str(Path(dev) / video.name),
                                      _read(usb / "manufacturer"), product)
    return sorted(found.values(), key=lambda d: d.serial)


def find_digit(serial: str, sysfs: str | os.PathLike[str] = "/sys", dev: str = "/dev") -> DigitInfo:
    """The Digit with ``serial``; :class:`DeviceNotFoundError` naming the ones found otherwise."""
    digits = list_digits(sysfs, dev)
    for info in digits:
        if info.serial == serial:
            return info
    seen = ", ".join(d.serial for d in digits) or "none"
    raise DeviceNotFoundError(f"no Digit with serial {serial!r} (found: {seen}); is it plugged in with a "
                              "USB data cable, and may you read /dev/video* (group video/plugdev, "
                              "see docs/hardware/digit.md)?")
