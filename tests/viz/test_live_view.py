"""Watching rigs and episodes: rerun recordings (written headless and read back with rerun's own
reader) and MuJoCo's viewer, which says so in one line and carries on where there is no display."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from handsdk.cli import main
from handsdk.data import Recorder
from handsdk.viz import LiveView
from handsdk.viz.viewer import display_available

rr = pytest.importorskip("rerun")
from handsdk.viz.rerun_log import entity_paths  # noqa: E402

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))  # the data tests' fake recorded rig
from data_rigs import fake_rig, sine_policy  # noqa: E402

RIG_ENTITIES = {"/hand/position", "/tactile/index/normal", "/tactile/index/forces", "/tactile/thumb/normal",
                "/force_torque/index/force", "/force_torque/index/wrench", "/stage/position"}


def rows(recording: Path, entity: str) -> int:
    return sum(c.num_rows for c in rr.chunk.RrdReader(recording).stream() if c.entity_path == entity)


def test_an_episode_is_logged_on_one_timeline(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with fake_rig(with_camera=True) as rig, Recorder(rig, tmp_path / "runs", progress=False) as rec:
        episode = rec.run_episode(sine_policy(), 20, task="twist")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform.startswith("linux"):  # no viewer to open: one line naming --save
        assert main(["view", str(episode)]) == 2
    saved = tmp_path / "ep.rrd"
    assert main(["view", str(episode), "--save", str(saved)]) == 0
    assert RIG_ENTITIES | {"/camera/digit", "/hand/target"} <= entity_paths(saved)
    assert rows(saved, "/hand/position") == 20 and rows(saved, "/hand/target") == 20
    assert rows(saved, "/camera/digit") < 20  # at the camera's own 30 fps, not once per step


def test_a_live_rig_of_any_backend_is_logged_every_tick(tmp_path: Path) -> None:
    saved = tmp_path / "live.rrd"
    with LiveView(rerun_save=saved) as view, fake_rig(with_camera=True) as rig:
        view.watch(rig)
        for _ in range(5):
            rig.tick()
    assert RIG_ENTITIES | {"/camera/digit"} <= entity_paths(saved)
    assert rows(saved, "/hand/position") == 6  # before the first tick and after each


def test_record_and_replay_view_headless_and_log(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    saved = tmp_path / "rec.rrd"
    assert main(["record", "--rig", "seed", "--out", str(tmp_path / "runs"), "--steps", "4", "--view",
                 "--rerun", str(saved), "--quiet"]) == 0
    assert "no display" in capsys.readouterr().err
    assert entity_paths(saved) >= RIG_ENTITIES
    assert rows(saved, "/hand/position") == 5
    episode = next((tmp_path / "runs").glob("episode_*.h5"))
    replayed = tmp_path / "replay.rrd"  # a replay rig, logged through the same interfaces
    assert main(["replay", str(episode), "--rerun", str(replayed)]) == 0
    assert entity_paths(replayed) >= RIG_ENTITIES and rows(replayed, "/hand/position") == 5


def test_eval_logs_every_trial_and_a_watched_sweep_stays_here(tmp_path: Path) -> None:
    saved = tmp_path / "eval.rrd"
    args = ["eval", "--controller", "interpolation", "--no-baseline", "--tasks", "push", "--trials", "1",
            "--out", str(tmp_path / "eval"), "--quiet"]
    assert main([*args, "--rerun", str(saved)]) == 0
    assert rows(saved, "/hand/position") > 100  # the grasp's ticks and the skill's
    assert main([*args, "--rerun", str(tmp_path / "x.rrd"), "--workers", "2"]) == 2


def test_display_detection(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setenv("DISPLAY", ":0")
    assert display_available()
    if sys.platform.startswith("linux"):
        monkeypatch.delenv("DISPLAY")
        assert not display_available()
    assert not LiveView().active


def test_without_rerun_the_extra_is_named(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setitem(sys.modules, "rerun", None)  # as if not installed: importing it fails
    assert main(["record", "--rig", "seed", "--out", str(tmp_path / "runs"), "--steps", "1", "--quiet",
                 "--rerun", str(tmp_path / "r.rrd")]) == 2
    assert "pip install 'handsdk[viz]'" in capsys.readouterr().err


def test_world_of_finds_the_simulated_world_only() -> None:
    from handsdk.config import seed_rig_config
    from handsdk.rig import Rig
    from handsdk.viz.viewer import world_of

    with Rig.from_config(seed_rig_config()) as rig:
        assert world_of(rig) is rig.resources.timebase
    with fake_rig() as rig:
        assert world_of(rig) is None
