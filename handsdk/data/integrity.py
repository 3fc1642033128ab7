"""Checking an episode file before and after HDF5 opens it, so that a damaged file fails fast.

- :func:`probe` reads the HDF5 superblock by hand: not HDF5 at all, or a finished file cut
  shorter than the end of file the superblock records, is refused before HDF5 sees it; the
  superblock's consistency flags say whether a writer still has (or had, when it died) the file
  open.
- :func:`open_hdf5` opens read-only, in SWMR mode only for a file a writer left open, with few
  metadata read attempts: HDF5 retries a failed metadata checksum under SWMR with exponential
  back-off (100 attempts by default, hours in all), which made a damaged file hang its reader.
- :func:`metadata_digest` hashes every attribute and the layout of every dataset, because HDF5
  does not checksum attributes kept in dense storage (a fractal heap): the writer stores it, the
  reader compares. Raw data is covered by HDF5's per-chunk Fletcher-32 filter.
- :func:`writer_identity` / :func:`writer_is_alive` tell a recording in progress from one whose
  writer died.

Superblock versions 2 and 3, HDF5 File Format Specification 3.0, section II.A: signature (8),
version, size of offsets, size of lengths, consistency flags (bit 0 open for write, bit 2 SWMR
write), then base, superblock extension, end-of-file and root group addresses.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import socket
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from handsdk.data.errors import EpisodeCorruptError, EpisodeFormatError

logger = logging.getLogger(__name__)

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
DIGEST_ATTR = "metadata_sha256"
SWMR_READ_ATTEMPTS = 12  # back-off 1 ns doubling: about 4 us in all, against hours by default


@dataclass(frozen=True)
class FileProbe:
    """What the superblock says about a file.

    Attributes:
        size: bytes on disk.
        end_of_file: where the superblock says the file ends (None for superblock v0/v1).
        open_for_write: a writer has the file open, or died with it open.
    """

    size: int
    end_of_file: int | None
    open_for_write: bool

    @property
    def is_cut_short(self) -> bool:
        return self.end_of_file is not None and self.size < self.end_of_file

    @property
    def cut_short_note(self) -> str:
        return (f"cut short at {self.size} of its {self.end_of_file} bytes (an interrupted copy or "
                f"transfer?)")


def probe(path: Path) -> FileProbe:
    """Check that ``path`` is an HDF5 file that is not cut short.

    Raises:
        EpisodeFormatError: missing, unreadable or not HDF5.
        EpisodeCorruptError: shorter than its superblock says.
    """
    try:
        with path.open("rb") as fh:
            head = fh.read(64)
            size = os.fstat(fh.fileno()).st_size
    except OSError as err:
        raise EpisodeFormatError(f"cannot read episode {path}: {err.strerror or err}") from err
    if not head.startswith(HDF5_SIGNATURE):
        raise EpisodeFormatError(f"{path} is not an HDF5 file (no HDF5 signature), so not an episode")
    version = head[8]
    if version not in (2, 3):
        return FileProbe(size, None, False)
    width = head[9]
    if width not in (2, 4, 8) or len(head) < 12 + 4 * width:
        raise EpisodeCorruptError(f"episode {path} is damaged: its HDF5 superblock is cut short or invalid")
    base = int.from_bytes(head[12:12 + width], "little")
    found = FileProbe(size, base + int.from_bytes(head[12 + 2 * width:12 + 3 * width], "little"),
                      bool(head[11] & 0b101))
    if found.is_cut_short and not found.open_for_write:  # a writer that died mid-flush may leave
        raise EpisodeCorruptError(f"episode {path} is damaged: {found.cut_short_note}")  # that: try
    return found


@cache
def _hdf5_library() -> ctypes.CDLL | None:
    """The libhdf5 h5py has loaded (for the one setting h5py does not expose)."""
    try:
        with open("/proc/self/maps") as maps:
            for line in maps:
                lib = line.rsplit(maxsplit=1)[-1]
                if "/libhdf5" in lib and ".so" in lib and "_hl" not in lib:
                    hdf5 = ctypes.CDLL(lib)
                    hdf5.H5Pset_metadata_read_attempts.argtypes = [ctypes.c_int64, ctypes.c_uint]
                    return hdf5
    except (OSError, AttributeError):
        pass
    logger.warning("libhdf5 not found among the loaded libraries: a damaged partial episode may "
                   "keep its reader retrying (HDF5's SWMR back-off)")
    return None


def open_hdf5(path: Path, swmr: bool) -> h5py.File:
    """Open read-only without file locking; in SWMR mode with few metadata read attempts.

    Raises:
        OSError: HDF5 cannot open it (the caller turns this into an episode error).
    """
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_libver_bounds(h5py.h5f.LIBVER_EARLIEST, h5py.h5f.LIBVER_LATEST)
    fapl.set_fclose_degree(h5py.h5f.CLOSE_STRONG)
    fapl.set_file_locking(False, True)
    flags = h5py.h5f.ACC_RDONLY
    if swmr:
        flags |= h5py.h5f.ACC_SWMR_READ
        hdf5 = _hdf5_library()
        if hdf5 is not None:
            hdf5.H5Pset_metadata_read_attempts(fapl.id, SWMR_READ_ATTEMPTS)
    return h5py.File(h5py.h5f.open(os.fsencode(path), flags, fapl=fapl))


def metadata_digest(f: h5py.File, with_shapes: bool) -> str:
    """SHA-256 over every attribute (but the digest's own) and every object's name, type and
    layout; ``with_shapes`` also covers dataset lengths (fixed once the episode is finished)."""
    h = hashlib.sha256()

    def add(name: str, obj: h5py.Group | h5py.Dataset) -> None:
        h.update(f"{name}\0{type(obj).__name__}\0".encode())
        for key in sorted(k for k in obj.attrs if k != DIGEST_ATTR):
            h.update(f"{key}={_canonical(obj.attrs[key])!r}\0".encode())
        if isinstance(obj, h5py.Dataset):
            shape = obj.shape if with_shapes else obj.shape[1:]
            h.update(f"{obj.dtype.str}{shape}{obj.maxshape}{obj.chunks}{obj.compression}\0".encode())

    add("/", f)
    f.visititems(add)
    return h.hexdigest()


def _canonical(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode(errors="replace")
    if isinstance(value, np.ndarray):
        return (value.dtype.str, value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def writer_identity() -> dict[str, Any]:
    """Root attributes naming the writing process, for :func:`writer_is_alive`."""
    return {"writer_host": socket.gethostname(), "writer_boot": _boot_id(),
            "writer_pid": os.getpid(), "writer_started": _process_stat(os.getpid())[1]}


def writer_is_alive(attrs: Mapping[str, Any]) -> bool | None:
    """Whether the process that wrote the file still runs (None: written on another host)."""
    if attrs.get("writer_host") != socket.gethostname() or "writer_pid" not in attrs:
        return None
    if attrs.get("writer_boot") != _boot_id():
        return False  # the machine restarted since
    pid = int(attrs["writer_pid"])
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # exists, another user's
    state, started = _process_stat(pid)
    return state != "Z" and started == attrs.get("writer_started")  # a zombie, or the pid reused


def _boot_id() -> str:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return ""


def _process_stat(pid: int) -> tuple[str, int]:
    """A process's state letter and start time in clock ticks since boot (Linux
    ``/proc/PID/stat`` fields 3 and 22; ``("", 0)`` elsewhere)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return "", 0
    return fields[0], int(fields[19])
