"""The recorder and the file it writes, opened with h5py alone (no handsdk reader)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pytest
from data_rigs import fake_rig, sine_policy

from handsdk.data import Episode, Recorder, episode_paths
from handsdk.data.errors import RecordingError
from handsdk.data.integrity import writer_identity, writer_is_alive
from handsdk.interfaces import ConfigurationError, JointTarget


@dataclass(frozen=True)
class _Outcome:  # stands in for handsdk.sim.tasks.outcome.Outcome
    success: bool
    final_error_m: float


def test_file_opens_with_h5py_alone_and_has_the_metadata(tmp_path: Path) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        with rec.episode(task="twist", task_parameter=-1.0, object={"shape": "sphere"},
                         stage_offset=[0.0025, 0, 0], controller="sine") as ep:
            for _ in range(30):
                obs = rig.observe()
                ep.record(obs, rig.hand.command(sine_policy()(obs)))
                rig.tick()
            ep.outcome = _Outcome(True, 0.001)
    path = tmp_path / "episode_000000.h5"
    with h5py.File(path, "r") as f:
        assert f.attrs["format"] == "handsdk.episode" and f.attrs["status"] == "complete"
        assert f.attrs["task"] == "twist" and f.attrs["task_parameter"] == -1.0
        assert json.loads(f.attrs["stage_offset"]) == [0.0025, 0, 0]
        assert json.loads(f.attrs["outcome"]) == {"success": True, "final_error_m": 0.001}
        assert json.loads(f.attrs["object"]) == {"shape": "sphere"}
        assert f.attrs["controller"] == "sine"
        assert json.loads(f.attrs["hand"])["joint_names"][0] == "index_0"
        assert f["streams/tactile/index/forces"].shape == (30, 24, 3)
        assert f["streams/tactile/index/forces"].attrs["unit"] == "N"
        assert f["streams/hand/positions"].attrs["unit"] == "rad"
        assert json.loads(f["streams/tactile/index"].attrs["layout"])["name"] == "seed_fingertip_24"
        assert f["streams/hand"].attrs["rate_hz"] == pytest.approx(100.0)
        # the slow F/T streams at its own rate, with its own timestamps
        assert f["streams/force_torque/index/time"].shape == (15,)
        assert f["streams/force_torque/index"].attrs["rate_hz"] == pytest.approx(50.0)
        assert f["steps/action"].shape == (30, 16)
        assert f["steps/index/force_torque/index"][:6].tolist() == [0, 0, 1, 1, 2, 2]


def test_frame_k_is_the_observation_before_action_k_and_the_action_is_what_was_sent(tmp_path: Path) -> None:
    far = JointTarget(np.full(16, 1.0))  # far from home: the safety layer clamps each step
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        with rec.episode() as ep:
            observed, sent = [], []
            for _ in range(5):
                obs = rig.observe()
                observed.append(obs.hand.positions)
                sent.append(rig.hand.command(far).positions)
                ep.record(obs, JointTarget(sent[-1]))
                rig.tick()
    e = Episode.open(tmp_path / "episode_000000.h5")
    np.testing.assert_array_equal(e.at_steps("hand", "positions"), np.array(observed))
    np.testing.assert_array_equal(e.steps.action, np.array(sent))
    assert not np.allclose(e.steps.action[0], 1.0)  # clamped, as sent, not as asked
    np.testing.assert_array_equal(e.at_steps("hand", "positions")[1], e.steps.action[0])


def test_episodes_are_numbered_one_per_trial(tmp_path: Path) -> None:
    for _ in range(2):
        with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
            rec.run_episode(sine_policy(), 5)
            rec.run_episode(sine_policy(), 5)
    assert [p.name for p in episode_paths(tmp_path)] == [f"episode_00000{i}.h5" for i in range(4)]


def test_an_exception_keeps_the_episode_marked_aborted(tmp_path: Path) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        with pytest.raises(RuntimeError):
            with rec.episode() as ep:
                ep.record(rig.observe(), None)
                raise RuntimeError("object dropped")
    e = Episode.open(tmp_path / "episode_000000.h5")
    assert e.attrs["status"] == "aborted" and "object dropped" in e.attrs["error"]
    assert len(e.steps) == 1 and not e.steps.has_action[0]


def test_memory_is_bounded_by_the_flush_interval(tmp_path: Path) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False, flush_every_s=0.1) as rec:
        with rec.episode() as ep:
            for _ in range(500):
                ep.record(rig.observe(), None)
                rig.tick()
                # fewer steps than one interval (10 at 0.1 s) are ever held only in memory
                assert ep._writer is not None and ep._writer.n_steps - ep._writer.durable_steps < 10
    assert len(Episode.open(tmp_path / "episode_000000.h5").steps) == 500


def test_progress_is_shown_when_asked(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with fake_rig() as rig, Recorder(rig, tmp_path, progress=True) as rec:
        rec.run_episode(sine_policy(), 12)
    err = capsys.readouterr().err
    assert "episode_000000.h5" in err and "0/12" in err and "step/s" in err


def test_misuse_gives_typed_errors(tmp_path: Path) -> None:
    with fake_rig() as rig:
        with pytest.raises(ConfigurationError, match="flush_every_s must be a positive"):
            Recorder(rig, tmp_path, flush_every_s=0)
        with Recorder(rig, tmp_path, progress=False) as rec:
            with pytest.raises(ConfigurationError, match="at least one step"):
                rec.run_episode(sine_policy(), 0)
            with rec.episode() as ep:
                with pytest.raises(RecordingError, match="already being recorded"):
                    rec.episode()
                ep.record(rig.observe(), None)
                rig.tick()
                obs = rig.observe()
                frame = obs.tactile["index"]
                bad = dataclasses.replace(frame, counts=frame.counts[:3], forces=frame.forces[:3])
                with pytest.raises(RecordingError, match="change its shape"):
                    ep.record(dataclasses.replace(obs, tactile={**obs.tactile, "index": bad}), None)


def test_a_writer_is_alive_only_while_its_process_runs() -> None:
    mine = writer_identity()
    assert writer_is_alive(mine) is True
    assert writer_is_alive({**mine, "writer_started": mine["writer_started"] + 1}) is False  # pid reused
    assert writer_is_alive({**mine, "writer_boot": "another boot"}) is False
    assert writer_is_alive({**mine, "writer_host": "elsewhere"}) is None
