"""``handsdk record``, ``handsdk replay`` and ``handsdk dataset info``, on the MuJoCo and replay rigs."""

from __future__ import annotations

from pathlib import Path

import cv2
import h5py
import pytest

from handsdk.cli import main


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
