"""Crash safety: SIGKILL mid-recording, unwritable paths, full disks."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from data_rigs import fake_rig

from handsdk.data import Episode, Recorder, StorageError
from handsdk.data import writer as writer_module

HERE = Path(__file__).parent
ROOT = HERE.parents[1]

CHILD = textwrap.dedent(
    """
    import sys
    sys.path[:0] = [{here!r}, {root!r}]
    from data_rigs import fake_rig, sine_policy
    from handsdk.data import Recorder
    out = sys.argv[1]
    with fake_rig() as rig, Recorder(rig, out, progress=False, flush_every_s=1.0) as rec:
        rec.run_episode(sine_policy(), 150, task="twist")
        print("finished", flush=True)
        with rec.episode(task="push") as ep:
            policy = sine_policy()
            while True:                       # until killed
                obs = rig.observe()
                ep.record(obs, rig.hand.command(policy(obs)))
                rig.tick()
                if ep._writer is not None and ep.n_steps % 100 == 0:
                    print("step", ep.n_steps, ep._writer.n_flushes, flush=True)
    """
)


def test_sigkill_mid_episode_keeps_finished_episodes_and_all_but_the_last_second(tmp_path: Path) -> None:
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(here=str(HERE), root=str(ROOT)))
    child = subprocess.Popen([sys.executable, str(script), str(tmp_path / "runs")],
                             stdout=subprocess.PIPE, text=True)
    assert child.stdout is not None
    last_step = 0
    try:
        assert child.stdout.readline().strip() == "finished"
        for line in child.stdout:
            _, steps, _flushes = line.split()
            last_step = int(steps)
            if last_step >= 450:  # 4.5 s of episode time written, mid-flush-interval
                break
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL

    finished = Episode.open(tmp_path / "runs" / "episode_000000.h5")
    assert finished.attrs["status"] == "complete" and len(finished.steps) == 150

    partial = tmp_path / "runs" / "episode_000001.partial.h5"
    with h5py.File(partial, "r", swmr=True) as f:  # the format's own library, no handsdk
        n = f["steps/time"].shape[0]
        assert f.attrs["task"] == "push"
        rows = f["steps/index/hand"][:n]
        assert rows.max() < f["streams/hand/time"].shape[0]
    # at most the last second (100 steps at 100 Hz) is lost, and what is there is whole
    assert n >= last_step - 100
    episode = Episode.open(partial)
    assert episode.is_partial and len(episode.steps) == n
    assert np.all(np.isfinite(episode.steps.action))


def test_unwritable_folder_gives_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    with fake_rig() as rig:
        with pytest.raises(StorageError, match="cannot create recording folder"):
            Recorder(rig, blocker / "runs")


def test_unwritable_file_gives_a_clear_error(tmp_path: Path) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path / "runs", progress=False) as rec:
        (tmp_path / "runs").rmdir()
        (tmp_path / "runs").write_text("")  # the folder became a file after the recorder opened
        with pytest.raises(StorageError, match="cannot create episode file"):
            with rec.episode() as ep:
                ep.record(rig.observe(), None)


def test_full_disk_keeps_what_was_flushed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False, flush_every_s=0.1) as rec:
        with pytest.raises(StorageError, match="Free disk space"):
            with rec.episode() as ep:
                for k in range(100):
                    if k == 55:
                        assert ep._writer is not None
                        flushed = ep._writer._steps.written

                        def full(self: object) -> None:
                            raise OSError(errno.ENOSPC, "No space left on device")
                        monkeypatch.setattr(writer_module._Buffer, "write", full)
                    ep.record(rig.observe(), None)
                    rig.tick()
    episode = Episode.open(tmp_path / "episode_000000.partial.h5")
    assert len(episode.steps) == flushed > 30  # every flush before the disk filled


def test_sigkill_of_handsdk_record_on_the_mujoco_rig(tmp_path: Path) -> None:
    """The real command on the real sim rig, read by a second process while it writes, then killed."""
    out = tmp_path / "runs"
    child = subprocess.Popen(
        [sys.executable, "-m", "handsdk.cli", "record", "--rig", "seed", "--seconds", "600", "--out", str(out),
         "--controller", "sine", "--quiet"],
        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )
    partial = out / "episode_000000.partial.h5"
    seen = 0
    try:
        for _ in range(3000):  # poll the file (SWMR lets us read while it is written), at most ~60 s
            if partial.exists():
                try:
                    with h5py.File(partial, "r", swmr=True) as f:
                        seen = f["steps/time"].shape[0]
                except OSError:
                    pass  # created but not yet in SWMR mode
            if seen >= 300 or child.poll() is not None:
                break
            time.sleep(0.02)
        assert child.poll() is None, child.stderr.read().decode() if child.stderr else ""
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert seen >= 300
    episode = Episode.open(partial)
    assert len(episode.steps) >= seen and episode.attrs["rig_name"] == "seed_allegro_uskin"
    assert episode.stream("tactile/index").fields["counts"].shape[1:] == (24, 3)
    np.testing.assert_allclose(np.diff(episode.steps.time), 0.01, atol=1e-9)


FULL_CHILD = textwrap.dedent(
    """
    import resource, signal, sys
    sys.path[:0] = [{here!r}, {root!r}]
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # a write past the limit fails with EFBIG
    from data_rigs import fake_rig, sine_policy
    from handsdk.data import Recorder, StorageError
    with fake_rig() as rig, Recorder(rig, sys.argv[1], progress=False, flush_every_s=0.2) as rec:
        resource.setrlimit(resource.RLIMIT_FSIZE, (2_000_000, 2_000_000))
        try:
            rec.run_episode(sine_policy(), 100_000)
        except StorageError as err:
            print("StorageError:", str(err).splitlines()[0], flush=True)
    """
)


def test_a_real_failed_write_gives_a_clear_error_and_the_file_stays_readable(tmp_path: Path) -> None:
    """The file-size limit makes the OS refuse writes as a full disk would (without root)."""
    script = tmp_path / "child.py"
    script.write_text(FULL_CHILD.format(here=str(HERE), root=str(ROOT)))
    result = subprocess.run([sys.executable, str(script), str(tmp_path / "runs")], capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "StorageError: writing episode" in result.stdout and "MB free for the episode file" in result.stdout
    episode = Episode.open(tmp_path / "runs" / "episode_000000.partial.h5")
    assert len(episode.steps) > 100
    assert np.all(np.diff(episode.steps.time) > 0)
    assert np.all(np.diff(episode.stream("tactile/index").time) > 0)
