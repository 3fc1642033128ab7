"""The Digit driver in the loop: OpenCV reads the emulator's MJPEG stream over loopback."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.drivers.digit import DigitCamera, DigitConfig, find_digit, list_digits
from handsdk.drivers.digit.driver import led_control_value
from handsdk.interfaces.camera import to_raw
from handsdk.interfaces.errors import (
    ConfigurationError,
    DeviceNotFoundError,
    DeviceTimeoutError,
    ProtocolError,
    SafetyLimitError,
)
from handsdk.sim.emulators.digit_stream import DigitStreamEmulator, synthetic_frames
from handsdk.testing.camera import check_camera


@pytest.fixture(scope="module")
def frames() -> list[np.ndarray]:
    return synthetic_frames(20)


@pytest.fixture
def server(frames: list[np.ndarray]) -> Iterator[DigitStreamEmulator]:
    with DigitStreamEmulator(frames) as emulator:
        yield emulator


def _config(server: DigitStreamEmulator, **kw: Any) -> DigitConfig:
    return DigitConfig(source=server.url, stall_timeout=0.5, reconnect_interval=0.2, **kw)


def _until(condition: Any, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError("condition not met in time")
        time.sleep(0.02)


def test_the_conformance_kit_passes_on_the_driver_in_the_loop(server: DigitStreamEmulator) -> None:
    assert len(check_camera(lambda: DigitCamera("thumb", _config(server)))) == 8


def test_frames_arrive_in_the_vendors_orientation_or_raw(server: DigitStreamEmulator,
                                                         frames: list[np.ndarray]) -> None:
    with DigitCamera("thumb", _config(server)) as vendor, \
            DigitCamera("thumb", _config(server, orientation="raw")) as raw:
        v, r = vendor.wait_for_frame(), raw.wait_for_frame()
        assert v.image.shape == (320, 240, 3) and r.image.shape == (240, 320, 3)
        # JPEG on the way: the frame is one of the served ones, within compression error
        assert min(np.abs(v.image.astype(int) - f.astype(int)).mean() for f in frames) < 3.0
        assert min(np.abs(r.image.astype(int) - to_raw(f).astype(int)).mean() for f in frames) < 3.0


def test_dropped_frames_are_counted_and_skip_numbers(server: DigitStreamEmulator) -> None:
    with DigitCamera("thumb", _config(server)) as camera:
        before = camera.wait_for_frame()
        dropped = camera.dropped_frames
        server.faults.drop(12)
        seen = [camera.wait_for_frame() for _ in range(20)]
        # the 12, measured on arrival times: a loaded machine may deliver the frame before the gap
        # late and shorten it, so only most of them are asserted
        assert camera.dropped_frames - dropped >= 6
        numbers = [before.frame_number] + [f.frame_number for f in seen]
        assert numbers == sorted(set(numbers))
        assert numbers[-1] - numbers[0] >= len(seen) + 6


def test_a_stall_is_a_timeout_and_the_stream_comes_back(server: DigitStreamEmulator) -> None:
    with DigitCamera("thumb", _config(server)) as camera:
        last = camera.wait_for_frame()
        server.faults.stall = True
        time.sleep(0.7)
        with pytest.raises((DeviceTimeoutError, DeviceNotFoundError)):
            camera.read()  # never the last frame again as if new
        server.faults.stall = False
        _until(lambda: _reads(camera))
        assert camera.read().frame_number > last.frame_number


def _reads(camera: DigitCamera) -> bool:
    try:
        camera.read()
        return True
    except (DeviceTimeoutError, DeviceNotFoundError):
        return False


def _error(camera: DigitCamera) -> type[Exception] | None:
    try:
        camera.read()
    except (DeviceTimeoutError, DeviceNotFoundError) as err:
        return type(err)
    return None


def test_an_unplug_is_device_not_found_then_it_reconnects(server: DigitStreamEmulator) -> None:
    with DigitCamera("thumb", _config(server)) as camera:
        last = camera.wait_for_frame()
        server.faults.disconnect(refuse_for=1.5)
        _until(lambda: _error(camera) is DeviceNotFoundError)  # "...; reconnecting every 0.2 s"
        _until(lambda: _reads(camera))
        assert camera.read().frame_number > last.frame_number and camera.stats.reconnects >= 1


def test_a_wrong_resolution_is_a_protocol_error_never_a_frame(server: DigitStreamEmulator) -> None:
    server.faults.wrong_resolution = True
    with pytest.raises(ProtocolError, match="wrong resolution"):
        DigitCamera("thumb", _config(server)).connect()
    server.faults.wrong_resolution = False
    with DigitCamera("thumb", _config(server)) as camera:
        server.faults.wrong_resolution = True
        server.faults.disconnect(refuse_for=0.1)  # it comes back in another mode
        _until(lambda: camera.stats.bad_frames > 0)
        with pytest.raises(ProtocolError):
            camera.read()


def test_a_stream_source_refuses_other_modes_and_leds(server: DigitStreamEmulator) -> None:
    with DigitCamera("thumb", _config(server)) as camera:
        with pytest.raises(ConfigurationError, match="V4L2"):
            camera.set_stream_mode("VGA_30")
        with pytest.raises(ConfigurationError, match="LEDs"):
            camera.set_led_intensity((1, 2, 3))
        with pytest.raises(SafetyLimitError):
            camera.set_led_intensity((16, 0, 0))
        with pytest.raises(ConfigurationError, match="unknown stream mode"):
            camera.set_stream_mode("HD")


def test_nothing_listening_is_device_not_found() -> None:
    config = DigitConfig(source="http://127.0.0.1:9/stream.mjpg", connect_timeout=0.5, stall_timeout=0.3)
    with pytest.raises(DeviceNotFoundError):
        DigitCamera("thumb", config).connect()


def test_a_video_file_is_served_as_a_live_camera(tmp_path: Path, frames: list[np.ndarray]) -> None:
    path = str(tmp_path / "digit.avi")
    writer = cv2.VideoWriter(path, cv2.VideoWriter.fourcc(*"MJPG"), 30.0, (320, 240))  # raw, as streamed
    for f in frames:
        writer.write(cv2.cvtColor(to_raw(f), cv2.COLOR_RGB2BGR))
    writer.release()
    with DigitCamera("thumb", DigitConfig(source=path, stream_mode="QVGA_30")) as camera:
        seen = [camera.wait_for_frame() for _ in range(30)]  # past the end: the file starts again
        assert all(f.image.shape == (320, 240, 3) for f in seen)
        numbers = [f.frame_number for f in seen]
        assert numbers == sorted(set(numbers))
        assert camera.dropped_frames == 0  # gaps are measured on the file's own timestamps
        assert camera.stats.reconnects >= 1
    # a file of the other orientation is not the configured stream
    upright = str(_vendor_file(tmp_path, frames))
    with pytest.raises(ProtocolError, match="wrong resolution"):
        DigitCamera("thumb", DigitConfig(source=upright, stream_mode="QVGA_30")).connect()


def _vendor_file(tmp_path: Path, frames: list[np.ndarray]) -> Path:
    path = tmp_path / "upright.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 30.0, (240, 320))
    for f in frames:
        writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


# -- V4L2: what is sent to the device --------------------------------------------------------
class FakeV4l2:
    """Records the controls a V4L2 capture is sent; streams frames of the size it was set to."""

    def __init__(self) -> None:
        self.sets: list[tuple[int, float]] = []
        self.size = (640, 480)

    def set(self, prop: int, value: float) -> bool:
        self.sets.append((prop, value))
        if prop == cv2.CAP_PROP_FRAME_WIDTH:
            self.size = (int(value), self.size[1])
        elif prop == cv2.CAP_PROP_FRAME_HEIGHT:
            self.size = (self.size[0], int(value))
        return True

    def get(self, prop: int) -> float:
        return {cv2.CAP_PROP_FRAME_WIDTH: self.size[0], cv2.CAP_PROP_FRAME_HEIGHT: self.size[1],
                cv2.CAP_PROP_POS_MSEC: time.monotonic() * 1e3}.get(prop, 0.0)

    def read(self) -> tuple[bool, np.ndarray]:
        time.sleep(1 / 60)
        return True, np.zeros((self.size[1], self.size[0], 3), np.uint8)

    def release(self) -> None:
        pass


def _sysfs(root: Path, serial: str = "D20396", bcd: str = "0200") -> Path:
    usb = root / "devices" / "pci0000:00" / "usb1" / "1-2"
    video = usb / "1-2:1.0" / "video4linux" / "video2"
    meta = usb / "1-2:1.0" / "video4linux" / "video3"
    for folder in (video, meta):
        folder.mkdir(parents=True)
    (video / "index").write_text("0\n")
    (meta / "index").write_text("1\n")
    for name, value in (("idVendor", "2833"), ("idProduct", "0209"), ("product", "DIGIT"),
                        ("serial", serial), ("bcdDevice", bcd), ("manufacturer", "Facebook")):
        (usb / name).write_text(value + "\n")
    classdir = root / "class" / "video4linux"
    classdir.mkdir(parents=True)
    for node in (video, meta):
        (classdir / node.name).mkdir()
        (classdir / node.name / "device").symlink_to(node.parent.parent)
        (classdir / node.name / "index").write_text((node / "index").read_text())
    return root


@settings(max_examples=30, deadline=None)
@given(serial=st.text(st.characters(min_codepoint=33, max_codepoint=126), min_size=1, max_size=12),
       bcd=st.one_of(st.integers(0, 9999).map(lambda n: f"{n:04d}"), st.sampled_from(["\u00b2", "\u0663"]),
                     st.text(max_size=4)))
def test_any_serial_and_revision_text_is_read_as_udev_would(serial: str, bcd: str) -> None:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        digits = list_digits(_sysfs(Path(folder), serial=serial, bcd=bcd))
    assert [d.serial for d in digits] == [serial]
    text = bcd.strip()
    assert digits[0].revision == (int(text) if text.isascii() and text.isdigit() else 0)


def test_digits_are_found_by_serial_in_sysfs(tmp_path: Path) -> None:
    root = _sysfs(tmp_path)
    digits = list_digits(root)
    assert [(d.serial, d.revision, d.device) for d in digits] == [("D20396", 200, "/dev/video2")]
    assert find_digit("D20396", root).product == "DIGIT"
    with pytest.raises(DeviceNotFoundError, match="found: D20396"):
        find_digit("D99999", root)
    assert list_digits(tmp_path / "nothing") == []


def test_a_digit_gets_resolution_before_rate_and_its_leds(tmp_path: Path) -> None:
    root = _sysfs(tmp_path)
    fake = FakeV4l2()
    camera = DigitCamera("thumb", DigitConfig(serial="D20396", stream_mode="QVGA_30", led_intensity=(1, 2, 3)),
                         sysfs=str(root), open_capture=lambda source, timeout: fake)
    with camera:
        props = [p for p, _ in fake.sets]
        assert props[:3] == [cv2.CAP_PROP_FRAME_WIDTH, cv2.CAP_PROP_FRAME_HEIGHT, cv2.CAP_PROP_FPS]
        assert fake.sets[2] == (cv2.CAP_PROP_FPS, 30) and (cv2.CAP_PROP_ZOOM, 0x123) in fake.sets
        assert camera.read().image.shape == (320, 240, 3)
        camera.set_stream_mode("VGA_15")
        assert fake.sets[-3:] == [(cv2.CAP_PROP_FRAME_WIDTH, 640), (cv2.CAP_PROP_FRAME_HEIGHT, 480),
                                  (cv2.CAP_PROP_FPS, 15)]
        assert camera.wait_for_frame(2.0).image.shape == (640, 480, 3)
        assert camera.mm_per_pixel == pytest.approx(0.0487 / 2)  # the real Digit's scale at VGA
        assert camera.reference.image.shape == (640, 480, 3)
        camera.set_led_intensity((15, 0, 7))
        assert fake.sets[-1] == (cv2.CAP_PROP_ZOOM, 0xF07)


@given(rgb=st.tuples(*[st.integers(0, 15)] * 3), revision=st.integers(200, 999))
def test_the_led_value_packs_four_bits_per_channel(rgb: tuple[int, int, int], revision: int) -> None:
    value = led_control_value(rgb, revision)
    assert 0 <= value <= 4095
    assert ((value >> 8) & 15, (value >> 4) & 15, value & 15) == rgb


def test_old_firmware_has_one_led_level() -> None:
    assert led_control_value((15, 15, 15), 200) == 4095
    assert led_control_value((5, 5, 5), 100) == 85
    with pytest.raises(ConfigurationError, match="firmware"):
        led_control_value((5, 6, 5), 100)


def test_a_config_names_one_source() -> None:
    with pytest.raises(ValueError):
        DigitConfig()
    with pytest.raises(ValueError):
        DigitConfig(serial="D1", source="0")
    with pytest.raises(ValueError):
        DigitConfig(source="0", stream_mode="HD")


def test_without_opengl_the_emulator_serves_synthetic_frames(monkeypatch: pytest.MonkeyPatch) -> None:
    import handsdk.sim.emulators.digit_stream as stream

    def no_gl(*args: object, **kwargs: object) -> list[np.ndarray]:
        raise RuntimeError("an OpenGL platform library has not been loaded")

    monkeypatch.setattr(stream, "rendered_frames", no_gl)
    frames = stream.make_frames("render", 3)
    assert len(frames) == 3 and frames[0].shape == (320, 240, 3)
    with pytest.raises(DeviceNotFoundError):
        stream.make_frames("/no/such/video.mp4")
    with pytest.raises(ConfigurationError):
        DigitStreamEmulator([np.zeros((240, 320, 3), np.uint8)])  # raw, not the vendor's orientation


def test_the_driver_closes_a_loop_around_the_simulated_digit() -> None:
    """Press harder until the frames the driver reads (MuJoCo renders, MJPEG, OpenCV) say grasp."""
    import threading

    from handsdk.sim.digit_bench import DigitBench
    from handsdk.sim.emulators.digit_stream import LiveFrames
    from handsdk.tactile.digit_contact import DigitContactEstimator

    bench = DigitBench("stick")
    lock = threading.Lock()
    frames = LiveFrames(bench, lock=lock, optics=bench.optics)
    with DigitStreamEmulator(frames) as server, DigitCamera("thumb", DigitConfig(source=server.url)) as camera:
        estimator = DigitContactEstimator(np.asarray(camera.reference.image), bench.optics.geometry)
        force = 0.0
        for _ in range(60):
            contact = estimator.estimate(np.asarray(camera.wait_for_frame().image))
            if contact.grasped:
                break
            force += 0.05
            with lock:
                bench.press(0.001, 0.0, 0.3, force, settle=0.02)
        assert contact.grasped and 0.2 < force < 2.5
        assert abs(contact.angle - 0.3) < 0.03
        server.faults.wrong_resolution = True
        server.faults.disconnect(refuse_for=0.1)
        _until(lambda: camera.stats.bad_frames > 0)  # live frames are sent at the wrong size too
    bench.close()


def test_on_a_simulated_rigs_clock_frames_are_stamped_with_it_and_stalls_are_still_wall_time(
        server: DigitStreamEmulator) -> None:
    class SimClock:  # a rig's simulated time that nobody ticks
        def now(self) -> float:
            return 12.5

    with DigitCamera("thumb", _config(server), clock=SimClock()) as camera:
        assert camera.wait_for_frame().timestamp == 12.5
        server.faults.stall = True
        time.sleep(0.7)
        with pytest.raises((DeviceTimeoutError, DeviceNotFoundError)):
            camera.read()
