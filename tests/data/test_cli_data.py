"""``handsdk record``, ``handsdk replay`` and ``handsdk dataset info``, on the MuJoCo and replay rigs."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import h5py
import pytest
from data_rigs import fake_rig, record_killed_episode

from handsdk.cli import main
from handsdk.data import Episode, Recorder
from handsdk.data.datasets import SequenceDataset, TransitionDataset
from handsdk.data.errors import EpisodeEmptyError


def test_record_the_seed_rig_then_info_and_plot(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    assert main(["record", "--rig", "seed", "--out", str(out), "--episodes", "2", "--steps", "20",
                 "--controller", "sine", "--task", "push", "--task-parameter", "1",
                 "--object", "sphere_40", "--quiet"]) == 0
    with h5py.File(out / "episode_000001.h5", "r") as f:
        assert f["streams/tactile/index/counts"].shape == (20, 24, 3)
        assert f["streams/force_torque/thumb/torque"].shape == (20, 3)
        assert f["steps/action"].shape == (20, 16)
        assert f.attrs["task_parameter"] == 1.0 and f.attrs["controller"] == "sine"
        assert f.attrs["rig_name"] == "seed_allegro_uskin"
    capsys.readouterr()
    png = tmp_path / "ep.png"
    assert main(["dataset", "info", str(out), "--plot", str(png), "--episode", "1"]) == 0
    text = capsys.readouterr().out
    assert "episode_000000.h5: complete, 20 steps" in text and "2 episodes" in text
    assert "tactile/index 100 Hz" in text and "task push (+1)" in text
    image = cv2.imread(str(png))
    assert image is not None and image.shape[2] == 3


def test_replay_resends_the_recorded_actions(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "runs"
    main(["record", "--rig", "seed", "--out", str(out), "--steps", "15", "--controller", "sine", "--quiet"])
    capsys.readouterr()
    assert main(["replay", str(out / "episode_000000.h5")]) == 0
    assert "15 compared, max |diff| 0 rad" in capsys.readouterr().out
    assert main(["replay", str(out / "episode_000000.h5"), "--controller", "hold"]) == 0
    assert "max |diff| 0 rad" not in capsys.readouterr().out


def test_record_from_a_replay_rig_copies_the_episode(tmp_path: Path, recorded: Path) -> None:
    src = recorded / "episode_000000.h5"
    assert main(["record", "--rig", str(src), "--controller", "recorded", "--steps", "60",
                 "--out", str(tmp_path / "copy"), "--quiet"]) == 0
    with h5py.File(src, "r") as a, h5py.File(tmp_path / "copy" / "episode_000000.h5", "r") as b:
        assert (a["steps/action"][:] == b["steps/action"][:]).all()
        assert (a["streams/tactile/thumb/forces"][:] == b["streams/tactile/thumb/forces"][:]).all()
        assert (a["streams/force_torque/index/time"][:] == b["streams/force_torque/index/time"][:]).all()


def test_info_on_an_empty_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["dataset", "info", str(tmp_path)]) == 1
    assert "no episodes" in capsys.readouterr().out


@pytest.mark.parametrize("length", [["--steps", "0"], ["--steps", "-3"], ["--seconds", "-1"], ["--seconds", "0"],
                                    ["--episodes", "0"], ["--flush-every-s", "0"]])
def test_record_refuses_a_length_that_records_nothing_before_starting(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], length: list[str]
) -> None:
    out = tmp_path / "runs"
    assert main(["record", "--rig", "seed", "--out", str(out), "--quiet", *length]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{length[0]} must be" in err
    assert not out.exists()


def test_the_rigs_object_is_recorded(tmp_path: Path) -> None:
    assert main(["record", "--rig", "seed", "--out", str(tmp_path), "--steps", "2", "--quiet"]) == 0
    obj = json.loads(h5py.File(tmp_path / "episode_000000.h5", "r").attrs["object"])
    assert obj["shape"] == "sphere" and obj["size"] == pytest.approx(0.04)


def test_info_lists_every_file_marking_damaged_and_killed_ones(
    tmp_path: Path, recorded: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = recorded / "episode_000000.h5"
    (recorded / "episode_000001.h5").write_bytes(good.read_bytes()[:4096])  # cut to 4 KB
    killed = record_killed_episode(recorded, n_steps=150)
    assert main(["dataset", "info", str(recorded)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 5  # three finished files, the killed one, the summary
    assert lines[0].startswith("episode_000000.h5: complete, 60 steps")
    assert lines[1].startswith("episode_000001.h5: UNREADABLE: episode") and "cut short at 4096" in lines[1]
    assert lines[2].startswith("episode_000002.h5: complete")
    recovered = len(Episode.open(killed).steps)
    assert 0 < recovered < 150
    assert lines[3].startswith(f"{killed.name}: incomplete: the writer died, {recovered} steps (")
    assert lines[4].startswith("4 episodes (1 unreadable)")


def test_info_refuses_an_episode_out_of_range(recorded: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["dataset", "info", str(recorded), "--plot", str(recorded / "x.png"), "--episode", "3"]) == 2
    assert "--episode 3 is out of range" in capsys.readouterr().err and not (recorded / "x.png").exists()


def test_replay_of_a_file_that_is_no_episode_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for name, content in [("notes.h5", b"just text\n"), ("empty.h5", b"")]:
        (tmp_path / name).write_bytes(content)
        assert main(["replay", str(tmp_path / name)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not an HDF5 file" in err


def test_replay_says_a_recording_was_killed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    killed = record_killed_episode(tmp_path, n_steps=150)
    assert main(["replay", str(killed)]) == 0
    out = capsys.readouterr().out
    recovered = len(Episode.open(killed).steps)
    assert f"incomplete: the writer died, {recovered} steps (" in out
    assert f"{recovered} compared, max |diff| 0 rad" in out


def test_every_reader_refuses_an_empty_episode_clearly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        with rec.episode(task="twist"):
            pass  # opened, never a step
    path = tmp_path / "episode_000000.h5"
    assert main(["dataset", "info", str(path)]) == 0
    assert "episode_000000.h5: complete, 0 steps (empty)" in capsys.readouterr().out
    assert main(["dataset", "info", str(path), "--plot", str(tmp_path / "p.png")]) == 2
    assert "has no steps" in capsys.readouterr().err
    assert main(["replay", str(path)]) == 2
    assert "has no steps (complete, 0 steps (empty)): nothing to replay" in capsys.readouterr().err
    with pytest.raises(EpisodeEmptyError, match="nothing to learn from"):
        TransitionDataset([path])
    with pytest.raises(EpisodeEmptyError):
        SequenceDataset([path])
