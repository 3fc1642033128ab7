"""Damaged episode files: cut at any length or with bytes overwritten anywhere, a reader either
gives one typed, one-line error or the very data that was recorded, and never hangs (HDF5 under
SWMR used to retry a failed checksum for hours)."""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from pathlib import Path

import h5py
import numpy as np
import pytest
from data_rigs import fake_rig, record_killed_episode, sine_policy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handsdk.data import Episode, Recorder
from handsdk.data.errors import EpisodeCorruptError, EpisodeFormatError
from handsdk.data.integrity import SWMR_READ_ATTEMPTS, _hdf5_library

FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("finished")
    with fake_rig(with_camera=True) as rig, Recorder(rig, root, progress=False) as rec:
        return rec.run_episode(sine_policy(), 160, task="twist")


@pytest.fixture(scope="module")
def killed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return record_killed_episode(tmp_path_factory.mktemp("killed"))


def assert_same(a: Episode, b: Episode) -> None:
    assert a.attrs == b.attrs
    assert a.streams.keys() == b.streams.keys()
    for path, stream in a.streams.items():
        other = b.streams[path]
        np.testing.assert_array_equal(stream.time, other.time)
        assert stream.fields.keys() == other.fields.keys() and stream.attrs == other.attrs
        for name, values in stream.fields.items():
            np.testing.assert_array_equal(values, other.fields[name])
    for name in ("time", "action", "action_time", "has_action"):
        np.testing.assert_array_equal(getattr(a.steps, name), getattr(b.steps, name))
    for path, rows in a.steps.index.items():
        np.testing.assert_array_equal(rows, b.steps.index[path])


def read_damaged(original: Path, tmp_path: Path, damage: Callable[[bytearray], bytes]) -> None:
    """Damage a copy; it must fail with a one-line typed error or read as the original."""
    copy = tmp_path / original.name
    copy.write_bytes(damage(bytearray(original.read_bytes())))
    try:
        episode = Episode.open(copy)
    except EpisodeFormatError as err:
        assert "\n" not in str(err) and str(copy) in str(err)
        return
    assert_same(episode, Episode.open(original))


def cut(length: int) -> Callable[[bytearray], bytes]:
    return lambda data: bytes(data[:length])


def overwrite(offset: int, junk: bytes) -> Callable[[bytearray], bytes]:
    def damage(data: bytearray) -> bytes:
        at = offset % len(data)
        data[at:at + len(junk)] = junk[: len(data) - at]
        return bytes(data)
    return damage


@pytest.mark.timeout(300)
@FUZZ
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_a_finished_file_cut_anywhere(finished: Path, tmp_path: Path, fraction: float) -> None:
    read_damaged(finished, tmp_path, cut(int(fraction * finished.stat().st_size)))


@pytest.mark.timeout(300)
@FUZZ
@given(offset=st.integers(0, 1 << 40), junk=st.binary(min_size=1, max_size=16))
def test_a_finished_file_with_bytes_overwritten_anywhere(
    finished: Path, tmp_path: Path, offset: int, junk: bytes
) -> None:
    read_damaged(finished, tmp_path, overwrite(offset, junk))


@pytest.mark.timeout(300)
@FUZZ
@given(fraction=st.floats(0.0, 1.0, exclude_max=True))
def test_a_killed_recording_cut_anywhere(killed: Path, tmp_path: Path, fraction: float) -> None:
    read_damaged(killed, tmp_path, cut(int(fraction * killed.stat().st_size)))


@pytest.mark.timeout(300)
@FUZZ
@given(offset=st.integers(0, 1 << 40), junk=st.binary(min_size=1, max_size=16))
def test_a_killed_recording_with_bytes_overwritten_anywhere(
    killed: Path, tmp_path: Path, offset: int, junk: bytes
) -> None:
    read_damaged(killed, tmp_path, overwrite(offset, junk))


def test_the_reported_damage_gives_its_typed_error(finished: Path, killed: Path, tmp_path: Path) -> None:
    data = finished.read_bytes()
    (tmp_path / "4k.h5").write_bytes(data[:4096])
    with pytest.raises(EpisodeCorruptError, match="cut short at 4096 of its"):
        Episode.open(tmp_path / "4k.h5")
    (tmp_path / "killed_4k.partial.h5").write_bytes(killed.read_bytes()[:4096])
    with pytest.raises(EpisodeCorruptError, match="cut short"):
        Episode.open(tmp_path / "killed_4k.partial.h5")
    (tmp_path / "half.h5").write_bytes(data[: len(data) // 2])
    with pytest.raises(EpisodeCorruptError):
        Episode.open(tmp_path / "half.h5")
    # random bytes over the data area: the checksum of the chunk they fall in fails
    rng = np.random.default_rng(0)
    damaged = bytearray(data)
    damaged[len(data) // 2: len(data) // 2 + 4096] = rng.bytes(4096)
    (tmp_path / "noise.h5").write_bytes(bytes(damaged))
    with pytest.raises(EpisodeCorruptError, match="damaged"):
        Episode.open(tmp_path / "noise.h5")
    (tmp_path / "text.h5").write_text("not an episode\n")
    with pytest.raises(EpisodeFormatError, match="not an HDF5 file"):
        Episode.open(tmp_path / "text.h5")


def test_swmr_reads_give_up_after_a_few_attempts() -> None:
    """The setting that bounds a damaged partial file's read is reachable (h5py lacks it)."""
    hdf5 = _hdf5_library()
    assert hdf5 is not None
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    hdf5.H5Pset_metadata_read_attempts(fapl.id, SWMR_READ_ATTEMPTS)
    attempts = ctypes.c_uint()
    hdf5.H5Pget_metadata_read_attempts(ctypes.c_int64(fapl.id), ctypes.byref(attempts))
    assert attempts.value == SWMR_READ_ATTEMPTS


def test_a_killed_recording_says_its_writer_died(killed: Path) -> None:
    episode = Episode.open(killed)
    assert episode.is_partial and episode.writer_alive is False and episode.status == "recording"
    assert 100 <= len(episode.steps) <= 257
    assert episode.state.startswith(f"incomplete: the writer died, {len(episode.steps)} steps")
