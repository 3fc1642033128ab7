"""The DIGIT tactile camera: discovery by serial number, the OpenCV/V4L2 driver, its configuration.

See ``docs/hardware/digit.md`` for set-up (udev rule, permissions), stream modes and LEDs.
"""

from handsdk.drivers.digit.config import DigitConfig
from handsdk.drivers.digit.discovery import DigitInfo, find_digit, list_digits
from handsdk.drivers.digit.driver import DigitCamera

__all__ = ["DigitCamera", "DigitConfig", "DigitInfo", "find_digit", "list_digits"]
