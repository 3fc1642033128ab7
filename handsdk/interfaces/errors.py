"""The typed errors of handsdk.

Every error raised by handsdk derives from :class:`HandsdkError`; each kind is also the matching
built-in, so ``except TimeoutError`` catches a device timeout::

    HandsdkError
     ├── ConfigurationError      (ValueError)   bad configuration; names the field
     ├── DeviceNotFoundError     (LookupError)  nothing answers where the config points
     ├── ProtocolError           (ValueError)   malformed or unexpected bytes/frames
     ├── DeviceTimeoutError      (TimeoutError) a device did not answer in time
     ├── SafetyLimitError        (ValueError)   a command was refused before anything was sent
     ├── DeviceFaultError        (RuntimeError) the device reports a fault (over-temperature, ...)
     ├── NotConnectedError       (RuntimeError) call ``connect()`` first
     └── NotActiveError          (RuntimeError) call ``activate()`` first

A message says what happened, on which device, and what to do.
This module imports nothing from handsdk.
"""

from __future__ import annotations


class HandsdkError(Exception):
    """Root of every handsdk error."""


class ConfigurationError(HandsdkError, ValueError):
    """A configuration is invalid; the message names the offending field."""


class DeviceNotFoundError(HandsdkError, LookupError):
    """No device answers at the configured address (port, channel, URL)."""


class ProtocolError(HandsdkError, ValueError):
    """A frame or message broke the device protocol (length, checksum, unknown field)."""


class DeviceTimeoutError(HandsdkError, TimeoutError):
    """A device did not answer within the allowed time."""


class SafetyLimitError(HandsdkError, ValueError):
    """A command was refused by the safety layer; nothing was sent."""


class DeviceFaultError(HandsdkError, RuntimeError):
    """The device is in a fault state (over-temperature, lost frames, bus error)."""


class NotConnectedError(HandsdkError, RuntimeError):
    """The device is not connected; call ``connect()`` first."""


class NotActiveError(HandsdkError, RuntimeError):
    """The device is connected but not active; call ``activate()`` before moving it."""
