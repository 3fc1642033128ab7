"""handsdk episodes as a LeRobot dataset (v3.0): the layout, the features, nearest-previous
resampling, the videos, and LeRobot's own loader where it is installed."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.cli import main
from handsdk.data import Episode, Recorder
from handsdk.data.export_lerobot import CODEBASE_VERSION, RESAMPLING, _rows_at, export_lerobot
from handsdk.interfaces.errors import ConfigurationError

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))  # the data tests' fake recorded rig
from data_rigs import fake_rig, record_fake_episodes, sine_policy


@pytest.fixture(scope="module")
def episodes(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two episodes of a rig with a 30 fps camera, F/T at 50 Hz, the rest at the 100 Hz control rate."""
    root = tmp_path_factory.mktemp("episodes")
    paths = []
    for task in ("twist", "push"):
        with fake_rig(with_camera=True) as rig, Recorder(rig, root, progress=False) as rec:
            paths.append(rec.run_episode(sine_policy(), 25, task=task, task_parameter=-1.0 if task == "twist" else 1.0))
    return paths


@pytest.fixture(scope="module")
def exported(episodes: list[Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("lerobot") / "ds"
    assert main(["dataset", "export", "--format", "lerobot", *map(str, episodes), "--out", str(out)]) == 0
    return out


def test_info_lists_every_feature_with_dtype_shape_and_names(exported: Path) -> None:
    info = json.loads((exported / "meta" / "info.json").read_text())
    assert info["codebase_version"] == CODEBASE_VERSION and info["fps"] == 100
    assert info["total_episodes"] == 2 and info["total_tasks"] == 2 and info["splits"] == {"train": "0:2"}
    assert info["handsdk"]["resampling"] == RESAMPLING
    features = info["features"]
    assert features["observation.state"]["shape"] == [16] and len(features["observation.state"]["names"]) == 16
    assert features["observation.tactile.index"] == {"dtype": "float32", "shape": [24, 3], "names": ["taxel", "axis"],
                                                     "unit": "N"}
    assert features["observation.force_torque.thumb"]["names"] == ["fx", "fy", "fz", "tx", "ty", "tz"]
    assert features["observation.images.digit"]["dtype"] == "video"
    assert features["observation.images.digit"]["shape"] == [240, 320, 3]
    for key in ("timestamp", "frame_index", "episode_index", "index", "task_index", "action"):
        assert key in features
    table = pq.read_table(exported / "data" / "chunk-000" / "file-001.parquet")
    assert set(table.column_names) == {k for k, f in features.items() if f["dtype"] != "video"}
    assert np.array(table.column("observation.tactile.index").to_pylist()).shape == (25, 24, 3)
    stats = json.loads((exported / "meta" / "stats.json").read_text())
    assert set(stats) == set(features)
    assert np.array(stats["observation.images.digit"]["mean"]).shape == (3, 1, 1)
    assert stats["index"]["count"] == [info["total_frames"]]


def test_frames_hold_each_streams_newest_sample(exported: Path, episodes: list[Path]) -> None:
    ep = Episode.open(episodes[0])
    table = pq.read_table(exported / "data" / "chunk-000" / "file-000.parquet").to_pydict()
    ft = ep.stream("force_torque/index")  # 50 Hz: every sample is held over two frames
    times = ep.steps.time[0] + np.array(table["timestamp"], dtype=np.float64)
    for k, t in enumerate(times):
        row = int(np.searchsorted(ft.time, t + 1e-6, side="right")) - 1
        np.testing.assert_allclose(table["observation.force_torque.index"][k][:3], ft.fields["force"][max(row, 0)],
                                   rtol=1e-6)
    np.testing.assert_allclose(table["action"], ep.steps.action, rtol=1e-6)  # one frame per control step
    assert table["frame_index"] == list(range(25)) and table["index"] == list(range(25))
    assert len({tuple(f) for f in table["observation.force_torque.index"]}) <= 13  # held, not interpolated


def test_episodes_tasks_and_videos(exported: Path, episodes: list[Path]) -> None:
    import av

    rows = pq.read_table(exported / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    assert [(r["episode_index"], r["tasks"], r["dataset_from_index"], r["dataset_to_index"]) for r in rows] == [
        (0, ["twist"], 0, 25), (1, ["push"], 25, 50)]
    tasks = pq.read_table(exported / "meta" / "tasks.parquet").to_pandas() if _has_pandas() else None
    if tasks is not None:
        assert list(tasks.index) == ["twist", "push"]
    assert pq.read_table(exported / "meta" / "tasks.parquet").column("task").to_pylist() == ["twist", "push"]
    camera = Episode.open(episodes[1]).stream("camera/digit")
    with av.open(str(exported / "videos" / "observation.images.digit" / "chunk-000" / "file-001.mp4")) as video:
        stream = video.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in video.decode(stream)]
        assert stream.average_rate == 100
    assert len(frames) == rows[1]["length"] and frames[0].shape == (240, 320, 3)
    held = camera.fields["image"][_rows_at(camera.time, np.arange(25) / 100 + camera.time[0])]
    assert np.abs(np.array([f.mean() for f in frames]) - held.mean(axis=(1, 2, 3))).max() < 3  # lossy, close


def _has_pandas() -> bool:
    try:
        import pandas  # noqa: F401
    except ImportError:
        return False
    return True


def test_lerobot_loads_the_dataset(episodes: list[Path], tmp_path: Path) -> None:
    """LeRobot's own LeRobotDataset, where it installs (LeRobot 0.4 needs torchvision and
    torchcodec built for this torch; without them this is skipped and the tests above hold the
    layout to LeRobot's published v3.0 format)."""
    lerobot = pytest.importorskip("lerobot.datasets.lerobot_dataset")
    plain = record_fake_episodes(tmp_path / "plain", n_episodes=3, n_steps=40)  # no camera: no video decoder needed
    export_lerobot(plain, tmp_path / "ds", fps=50)
    ds = lerobot.LeRobotDataset("local/handsdk", root=tmp_path / "ds")
    assert (ds.num_episodes, ds.num_frames, ds.fps) == (3, 60, 50)
    item = ds[25]
    assert item["task"] == "push" and tuple(item["observation.tactile.index"].shape) == (24, 3)


def test_bad_exports_are_refused(episodes: list[Path], tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match="no episodes"):
        export_lerobot([], tmp_path / "a")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("")
    with pytest.raises(ConfigurationError, match="not empty"):
        export_lerobot(episodes, tmp_path / "full")
    other = record_fake_episodes(tmp_path / "plain", n_episodes=1, n_steps=5)  # no camera
    with pytest.raises(ConfigurationError, match="one rig"):
        export_lerobot([episodes[0], *other], tmp_path / "mixed")
    assert main(["dataset", "export", "--format", "lerobot", str(tmp_path / "nothing"), "--out",
                 str(tmp_path / "b")]) == 2


@given(st.lists(st.floats(0, 10), min_size=1, max_size=30), st.lists(st.floats(-1, 11), min_size=1, max_size=30))
def test_rows_at_picks_the_newest_sample_at_or_before(samples: list[float], queries: list[float]) -> None:
    times = np.sort(np.array(samples))
    rows = _rows_at(times, np.array(queries))
    for q, r in zip(queries, rows, strict=True):
        if q >= times[0]:
            assert times[r] <= q and (r == len(times) - 1 or times[r + 1] > q)
        else:
            assert r == 0
