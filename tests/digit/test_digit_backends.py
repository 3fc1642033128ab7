"""The camera conformance kit on the MuJoCo backend and both replay backends; the sim camera's
frames follow sim time and show the gel's contacts."""

from __future__ import annotations

from pathlib import Path

import cv2
import h5py
import numpy as np
import pytest

from handsdk.backends import RigResources, backend_class
from handsdk.interfaces.errors import ConfigurationError
from handsdk.replay.video import VideoReplayConfig, VideoTactileCamera
from handsdk.sim.camera_backend import MujocoTactileCamera
from handsdk.sim.digit_bench import DigitBench
from handsdk.sim.emulators.digit_stream import synthetic_frames
from handsdk.tactile.digit_contact import DigitContactEstimator
from handsdk.testing.camera import check_camera


@pytest.fixture(scope="module")
def bench() -> DigitBench:
    return DigitBench("stick")


def test_the_kit_passes_on_the_mujoco_camera(bench: DigitBench) -> None:
    names = check_camera(lambda: MujocoTactileCamera.on_bench(bench), advance=lambda: bench.tick(1 / 60))
    assert len(names) == 8


def test_the_sim_camera_numbers_frames_on_sim_time_and_sees_the_press(bench: DigitBench) -> None:
    bench.press(force=0.0)
    with MujocoTactileCamera.on_bench(bench, stream_mode="QVGA_30") as camera:
        first = camera.read()
        assert camera.read().frame_number == first.frame_number  # no time passed: the same frame
        bench.tick(1 / 30)
        assert camera.read().frame_number == first.frame_number + 1
        estimator = DigitContactEstimator.for_camera(camera)
        assert estimator.geometry == bench.optics.geometry
        bench.press(0.001, 0.0, 0.2, 2.0)
        contact = estimator.estimate(np.array(camera.read().image))
        assert contact.grasped and abs(contact.angle - 0.2) < 0.02
        camera.set_stream_mode("VGA_30")
        assert camera.read().image.shape == (640, 480, 3) == camera.reference.image.shape
        assert camera.mm_per_pixel == pytest.approx(bench.optics.geometry.mm_per_pixel / 2)
        camera.set_led_intensity((0, 0, 0))
        bench.press(force=0.0)
        assert camera.read().image.mean() < 60  # LEDs off: only the ambient light
    with MujocoTactileCamera.on_bench(bench, orientation="raw") as raw:
        assert raw.read().image.shape == (240, 320, 3)


def test_a_digit_on_the_thumb_of_the_composed_world_sees_the_object() -> None:
    from handsdk.config import seed_rig_config
    from handsdk.rig import Rig

    config = seed_rig_config()
    config["sim"] = {"fingertips": {"index": "uskin", "thumb": "digit"}}
    for role in ("tactile", "force_torque"):
        config[role].pop("thumb")
    config["camera"] = {"thumb": {"backend": "mujoco"}}
    with Rig.from_config(config) as rig:
        camera = rig.cameras["thumb"]
        assert isinstance(camera, MujocoTactileCamera)
        assert camera.read().image.shape == (320, 240, 3)
        rig.tick()
        assert camera.read().frame_number >= 0
    config["sim"] = {}
    with pytest.raises(ConfigurationError, match="not a Digit"):
        Rig.from_config(config)


def _video(tmp_path: Path, fps: float = 30.0) -> str:
    path = str(tmp_path / "digit.avi")
    writer = cv2.VideoWriter(path, cv2.VideoWriter.fourcc(*"MJPG"), fps, (240, 320))
    for frame in synthetic_frames(12):
        writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def test_the_kit_passes_on_a_replayed_video(tmp_path: Path) -> None:
    path = _video(tmp_path)
    resources = RigResources(config=None)
    config = VideoReplayConfig(path=path, loop=True)

    def make() -> VideoTactileCamera:
        camera = VideoTactileCamera.from_config("thumb", config, resources)
        return camera

    camera = make()
    assert camera.stream_mode.name == "QVGA_30" and camera.orientation == "vendor"
    check_camera(lambda: VideoTactileCamera(camera.name, path, loop=True, clock=camera.timebase),
                 advance=lambda: camera.timebase.tick(1 / 30))


def test_a_video_is_served_frame_by_frame_on_its_own_time(tmp_path: Path) -> None:
    camera = VideoTactileCamera("thumb", _video(tmp_path))
    with camera:
        numbers, stamps = [], []
        for _ in range(15):
            image = camera.read()
            numbers.append(image.frame_number)
            stamps.append(image.timestamp)
            camera.timebase.tick(1 / 30)
        assert numbers == list(range(12)) + [11, 11, 11]  # it stays on the last frame
        assert stamps[:12] == pytest.approx(np.arange(12) / 30)
        with pytest.raises(ConfigurationError):
            camera.set_stream_mode("VGA_30")
        camera.set_led_intensity((1, 1, 1))
        assert camera.commands[-1][1] == "set_led_intensity"


def test_the_backends_are_registered() -> None:
    assert backend_class("camera", "mujoco") is MujocoTactileCamera
    assert backend_class("camera", "video") is VideoTactileCamera
    assert backend_class("camera", "digit").__name__ == "DigitCamera"


def test_the_kit_passes_on_a_recorded_episodes_camera(tmp_path: Path) -> None:
    import sys

    sys.path.insert(0, str(Path(__file__).parents[1] / "data"))
    from data_rigs import fake_rig

    from handsdk.data import Recorder
    from handsdk.interfaces.hand import hold_target
    from handsdk.replay.backends import ReplayConfig, ReplayTactileCamera

    with fake_rig(with_camera=True) as rig, Recorder(rig, tmp_path, progress=False) as recorder:
        path = recorder.run_episode(lambda obs: hold_target(obs.hand), 100)
    config = ReplayConfig(episode=str(path), stream="camera/digit")
    latest: list[RigResources] = []

    def make() -> ReplayTactileCamera:  # each check replays from the start
        latest.append(RigResources(config=None))
        return ReplayTactileCamera.from_config("digit", config, latest[-1])

    replayed = make()
    assert replayed.orientation == "raw" and replayed.stream_mode.fps == 30
    with replayed:
        replayed.set_stream_mode("QVGA_60")  # logged; the frames stay the recorded ones
        assert replayed.read().image.shape == (240, 320, 3)
        with pytest.raises(ConfigurationError, match="cannot serve VGA_30"):
            replayed.set_stream_mode("VGA_30")
        assert [c[1:] for c in replayed.commands] == [("set_stream_mode", "QVGA_60"), ("set_stream_mode", "VGA_30")]
    check_camera(make, advance=lambda: latest[-1].timebase.tick(0.01))  # type: ignore[union-attr]


def test_in_the_composed_world_the_thumbs_image_shows_the_objects_penetration() -> None:
    import mujoco

    from handsdk.sim.config import SimConfig
    from handsdk.sim.world import World

    world = World(SimConfig(fingertips={"index": "uskin", "thumb": "digit"}))
    m, d = world.model, world.data
    gel = m.geom("thumb_gel").id
    frame = m.site("thumb_gel_frame").id
    radius = float(m.geom_size[m.geom("object").id][0])
    mujoco.mj_forward(m, d)
    normal = d.site_xmat[frame].reshape(3, 3)[:, 2]  # out of the gel
    qadr = m.jnt_qposadr[m.joint("object_free").id]
    d.qpos[qadr:qadr + 3] = d.site_xpos[frame] + normal * (radius - 4e-4)  # 0.4 mm into the gel
    mujoco.mj_forward(m, d)
    depths = [-d.contact[i].dist for i in range(d.ncon) if gel in (d.contact[i].geom1, d.contact[i].geom2)]
    assert depths and max(depths) == pytest.approx(4e-4, abs=2e-5)
    camera = MujocoTactileCamera(
        "thumb", world, "thumb_digit_camera", "thumb_gel")
    with camera:
        assert camera._renderer is not None
        indentation = camera._renderer.depth.indentation(d)
        # the 40 mm sphere as the tactile camera draws it: within 10 um of the physics
        assert float(indentation.max()) == pytest.approx(max(depths), abs=1e-5)
        rows, cols = np.nonzero(indentation > 0)
        assert abs(cols.mean() - 119.5) < 3 and abs(rows.mean() - 159.5) < 3  # at the gel centre


def test_the_simulated_digit_is_recorded_compressed_and_replayed(tmp_path: Path) -> None:
    from handsdk.config import seed_rig_config
    from handsdk.data import Recorder
    from handsdk.data.episode import Episode
    from handsdk.interfaces.hand import hold_target
    from handsdk.replay.backends import ReplayConfig, ReplayTactileCamera, replay_rig_config
    from handsdk.rig import Rig

    config = seed_rig_config()
    config["sim"] = {"fingertips": {"index": "uskin", "thumb": "digit"}}
    for role in ("tactile", "force_torque"):
        config[role].pop("thumb")
    config["camera"] = {"thumb": {"backend": "mujoco", "stream_mode": "QVGA_30"}}
    with Rig.from_config(config) as rig, Recorder(rig, tmp_path, progress=False) as recorder:
        path = recorder.run_episode(lambda obs: hold_target(obs.hand), 50)
    frames = Episode.open(path).stream("camera/thumb")
    assert len(frames) == 15 and frames.fields["image"].shape[1:] == (320, 240, 3)  # 30 fps over 0.5 s
    with h5py.File(path) as f:
        assert f["streams/camera/thumb/image"].compression == "gzip"
    with Rig.from_config(replay_rig_config(str(path))) as replay:
        camera = replay.cameras["thumb"]
        assert isinstance(camera, ReplayTactileCamera) and camera.orientation == "vendor"
        np.testing.assert_array_equal(camera.read().image, frames.fields["image"][0])
    latest: list[RigResources] = []

    def make() -> ReplayTactileCamera:
        latest.append(RigResources(config=None))
        return ReplayTactileCamera.from_config("thumb", ReplayConfig(episode=str(path)), latest[-1])

    check_camera(make, advance=lambda: latest[-1].timebase.tick(0.01))  # type: ignore[union-attr]
