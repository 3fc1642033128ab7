"""The typed errors of recording and reading episodes (all :class:`HandsdkError`)::

    HandsdkError
     ├── StorageError           (OSError)      an episode could not be written
     ├── RecordingError         (RuntimeError) a recording used out of order, or a device changed shape
     └── EpisodeFormatError     (ValueError)   not a readable handsdk episode (not HDF5, wrong format)
          ├── EpisodeCorruptError               damaged: cut short, a checksum failed, data unreadable
          └── EpisodeEmptyError                 an episode without a single step
"""

from __future__ import annotations

from handsdk.interfaces.errors import HandsdkError


class StorageError(HandsdkError, OSError):
    """An episode could not be written (unwritable path, full disk). What was flushed before stays
    readable; the message names the file."""


class RecordingError(HandsdkError, RuntimeError):
    """A recording was used out of order (a second episode while one is open) or a device's
    samples changed shape mid-episode."""


class EpisodeFormatError(HandsdkError, ValueError):
    """A file is not a readable handsdk episode."""


class EpisodeCorruptError(EpisodeFormatError):
    """An episode file is damaged: cut short, a checksum failed, or its data cannot be read."""


class EpisodeEmptyError(EpisodeFormatError):
    """An episode holds no step, so there is nothing to replay or learn from."""
