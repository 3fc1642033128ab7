"""Replay backends: recorded samples through the interfaces, on recorded time, kit-conformant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from data_rigs import sine_policy

from handsdk.backends import RigResources, backend_class
from handsdk.data import Episode
from handsdk.interfaces import ConfigurationError, JointTarget
from handsdk.replay import (
    ReplayConfig,
    ReplayForceTorque,
    ReplayHand,
    ReplayStage,
    ReplayTactileArray,
    replay_rig_config,
)
from handsdk.rig import Rig
from handsdk.testing.force_torque import check_force_torque


def test_registered_under_replay() -> None:
    assert backend_class("hand", "replay") is ReplayHand
    assert backend_class("tactile", "replay") is ReplayTactileArray
    assert backend_class("force_torque", "replay") is ReplayForceTorque
    assert backend_class("stage", "replay") is ReplayStage


def test_rig_serves_the_recording_on_recorded_time(episode: Path) -> None:
    recorded = Episode.open(episode)
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        for k in range(len(recorded.steps)):
            obs = rig.observe()
            assert obs.time == recorded.steps.time[k]
            np.testing.assert_array_equal(obs.hand.positions, recorded.at_steps("hand", "positions")[k])
            np.testing.assert_array_equal(obs.tactile["thumb"].forces, recorded.at_steps("tactile/thumb", "forces")[k])
            np.testing.assert_array_equal(obs.tactile["thumb"].counts, recorded.at_steps("tactile/thumb", "counts")[k])
            np.testing.assert_array_equal(obs.wrenches["index"].force, recorded.at_steps("force_torque/index", "force")[k])
            ft = recorded.stream("force_torque/index")
            assert obs.wrenches["index"].timestamp == ft.time[recorded.steps.index[ft.path][k]]
            assert not rig.timebase.is_finished
            rig.tick()
        assert rig.timebase.is_finished  # the tick after the last recorded step


def test_the_slow_stream_keeps_its_own_timestamps(episode: Path) -> None:
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        stamps = []
        for _ in range(6):
            stamps.append(rig.observe().wrenches["thumb"].timestamp)
            rig.tick()
    assert stamps == pytest.approx([0.0, 0.0, 0.02, 0.02, 0.04, 0.04])


def test_commands_are_logged_and_compared_with_the_recorded_actions(episode: Path) -> None:
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        hand = rig.hand
        assert isinstance(hand, ReplayHand)
        policy = sine_policy()  # the controller that made the recording
        for _ in range(70):  # past the end: time goes on, nothing more is compared
            obs = rig.observe()
            hand.command(policy(obs))
            rig.tick()
        same = hand.compare_with_recorded()
        assert same.steps.tolist() == list(range(60)) and same.max_abs_error == 0.0
        assert rig.timebase.is_finished and rig.time == pytest.approx(0.59 + 0.11)
        hand.commands.clear()
        hand.command(JointTarget(hand.read().positions + 0.01))
        hand.commands[-1] = (3, hand.commands[-1][1])
        assert hand.compare_with_recorded().max_abs_error > 0


def test_stage_moves_are_logged_and_waiting_lets_recorded_time_pass(episode: Path) -> None:
    with Rig.from_config(replay_rig_config(str(episode))) as rig:
        stage = rig.stage
        assert isinstance(stage, ReplayStage)
        stage.move_to([0.001, 0.0, 0.0])
        assert stage.commands[0][1] == "move_to"
        np.testing.assert_allclose(stage.commands[0][2], [0.001, 0, 0])
        stage.wait_idle(timeout=1.0)
        t0 = rig.time
        stage._wait(0.05)
        assert rig.time == pytest.approx(t0 + 0.05)


def test_missing_stream_is_a_clear_configuration_error(episode: Path) -> None:
    cfg = replay_rig_config(str(episode))
    cfg["tactile"]["middle"] = {"episode": str(episode)}
    with pytest.raises(ConfigurationError, match="no stream 'tactile/middle'"):
        Rig.from_config(cfg)


def test_force_torque_kit_passes_on_replay(episode: Path) -> None:
    resources = RigResources(config=None)
    cfg = ReplayConfig(episode=str(episode))
    make = lambda: ReplayForceTorque.from_config("index", cfg, resources)  # noqa: E731
    names = check_force_torque(make, advance=lambda: resources.timebase.tick(0.01))  # type: ignore[union-attr]
    assert "check_tare_removes_the_bias" in names


def _replay(cls: type, name: str, episode: Path, follow: bool = False):  # type: ignore[no-untyped-def]
    """A factory of fresh replay devices sharing one source, and the tick that advances it."""
    resources = RigResources(config=None)
    cfg = ReplayConfig(episode=str(episode), follow_commands=follow)
    make = lambda: cls.from_config(name, cfg, resources)  # noqa: E731
    make()  # creates the source and its timebase
    return make, lambda: resources.timebase.tick(0.01)  # type: ignore[union-attr]


def test_tactile_kit_passes_on_replay(episode: Path) -> None:
    from handsdk.testing.tactile import check_tactile_array

    make, tick = _replay(ReplayTactileArray, "index", episode)
    assert "check_tare_zeroes_an_unloaded_array" in check_tactile_array(make, advance=tick)


def test_hand_kit_passes_on_replay(episode: Path) -> None:
    from handsdk.testing.hand import check_hand

    make, tick = _replay(ReplayHand, "hand", episode)
    check_hand(make(), advance=tick, allow_motion=False).raise_if_failed()  # the recording as it is
    make, tick = _replay(ReplayHand, "hand", episode, follow=True)
    check_hand(make(), advance=tick).raise_if_failed()  # every check, commands followed


def test_stage_kit_passes_on_replay_following_commands(episode: Path) -> None:
    from handsdk.testing.stage import check_stage

    make, tick = _replay(ReplayStage, "stage", episode, follow=True)
    check_stage(make, advance=tick)
    make, _ = _replay(ReplayStage, "stage", episode, follow=True)
    check_stage(make)  # waiting through wait_idle(), which lets recorded time pass


def test_tare_on_a_replayed_array_recomputes_forces_from_counts(episode: Path) -> None:
    make, tick = _replay(ReplayTactileArray, "thumb", episode)
    with make() as array:
        recorded = array.read()
        assert np.abs(recorded.forces).max() > 0
        baseline = array.tare(n_samples=1)
        np.testing.assert_array_equal(baseline, recorded.counts)
        assert np.abs(array.read().forces).max() == 0.0
        tick()
        np.testing.assert_allclose(array.read().forces, (array.read().counts - baseline) / array.calibration.counts_per_newton)


def test_force_torque_kit_passes_on_a_replayed_mujoco_recording(tmp_path: Path) -> None:
    from handsdk.config import seed_rig_config
    from handsdk.data import Recorder
    from handsdk.interfaces.hand import hold_target

    with Rig.from_config(seed_rig_config()) as rig, Recorder(rig, tmp_path, progress=False) as rec:
        path = rec.run_episode(lambda obs: hold_target(obs.hand), 20, task="twist")
    resources = RigResources(config=None)
    cfg = ReplayConfig(episode=str(path))
    for name in ("index", "thumb"):
        check_force_torque(lambda: ReplayForceTorque.from_config(name, cfg, resources),  # noqa: B023
                           advance=lambda: resources.timebase.tick(0.01))  # type: ignore[union-attr]


def test_a_tactile_camera_is_recorded_at_its_own_rate_and_replayed(tmp_path: Path) -> None:
    from data_rigs import fake_rig

    from handsdk.data import Recorder
    from handsdk.replay import ReplayTactileCamera

    with fake_rig(with_camera=True) as rig, Recorder(rig, tmp_path, progress=False) as rec:
        path = rec.run_episode(sine_policy(), 30)
        rig.cameras["digit"].set_stream_mode("QVGA_60")
        with pytest.raises(Exception, match="did a device change its shape"):
            with rec.episode() as ep:
                ep.record(rig.observe(), None)
                rig.cameras["digit"].set_stream_mode("VGA_30")
                for _ in range(5):  # until the camera has a new frame
                    rig.tick()
                    ep.record(rig.observe(), None)
    recorded = Episode.open(path)
    frames = recorded.stream("camera/digit")
    assert len(frames) == 9 and frames.fields["image"].shape[1:] == (240, 320, 3)  # 30 fps in 0.3 s
    assert frames.rate_hz == pytest.approx(30.0)
    with Rig.from_config(replay_rig_config(str(path))) as replay:
        camera = replay.cameras["digit"]
        assert isinstance(camera, ReplayTactileCamera) and camera.stream_mode.name == "QVGA_30"
        for k in range(len(recorded.steps)):
            image = camera.read()
            row = recorded.steps.index["camera/digit"][k]
            assert image.timestamp == frames.time[row]
            np.testing.assert_array_equal(image.image, frames.fields["image"][row])
            replay.tick()
        camera.set_led_intensity((1, 2, 3))
        assert camera.commands[-1][1:] == ("set_led_intensity", (1, 2, 3))
