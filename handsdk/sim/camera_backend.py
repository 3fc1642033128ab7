"""``MujocoTactileCamera``: the Digit of a MuJoCo scene, rendered at its own rate on sim time.

Frames exist at the stream mode's rate of simulated time: frame ``k`` is the scene at
``k / fps`` (the newest one at or before now), rendered on first read with fresh sensor noise
(:mod:`handsdk.sim.digit_render`) and served again, same number, until the next is due. When
nothing touches the gel the frame is the background with noise, without rendering.

In a rig the scene is the rig's world (``sim.fingertips`` must put the ``"digit"`` module on the
configured finger); :meth:`MujocoTactileCamera.on_bench` serves a
:class:`~handsdk.sim.digit_bench.DigitBench` instead. Stream modes change the rendered size
(VGA: 640 x 480); LED intensity scales each LED's light (15 = full).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, Literal, Protocol, Self

import cv2
import mujoco
import numpy as np
from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.interfaces.camera import DIGIT_SPEC, Orientation, TactileCamera, to_raw
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import CameraImage
from handsdk.interfaces.specs import StreamMode
from handsdk.sim.digit_render import DigitOptics, DigitRenderer, Image

if TYPE_CHECKING:
    from handsdk.sim.digit_bench import DigitBench


class Scene(Protocol):
    model: mujoco.MjModel
    data: mujoco.MjData

    def now(self) -> float: ...


class MujocoCameraConfig(DeviceConfig):
    backend: Literal["mujoco"] = "mujoco"
    finger: str = Field("thumb", description="the finger wearing the 'digit' fingertip module")
    stream_mode: str = Field("QVGA_60", description="VGA_30, VGA_15, QVGA_60 or QVGA_30")
    orientation: Literal["vendor", "raw"] = Field("vendor", description="as the Digit driver's")
    background: str | None = Field(None, description="a real no-contact Digit frame (image file, vendor "
                                   "orientation) to paint contacts on; default: the simulated gel")
    seed: int = Field(0, description="of the sensor noise")


class MujocoTactileCamera(TactileCamera):
    """A simulated Digit over a scene's camera ``camera`` and gel geom ``gel``."""

    backend: ClassVar[str] = "mujoco"
    Config = MujocoCameraConfig

    def __init__(self, name: str, scene: Scene, camera: str, gel: str, *, stream_mode: str = "QVGA_60",
                 orientation: Orientation = "vendor", optics: DigitOptics | None = None,
                 background: Image | None = None, seed: int = 0) -> None:
        spec = dataclasses.replace(DIGIT_SPEC, default_mode=stream_mode)
        super().__init__(name, spec, clock=scene, orientation=orientation)
        self.scene, self._camera = scene, camera
        self._gel = scene.model.geom(gel).id
        self._optics = optics or DigitOptics()
        self._background, self._seed = background, seed
        self._renderer: DigitRenderer | None = None
        self._frame: CameraImage | None = None

    @classmethod
    def from_config(cls, name: str, config: MujocoCameraConfig, resources: RigResources) -> Self:
        from handsdk.sim.backends import shared_world
        from handsdk.sim.entities.base import prefixed
        from handsdk.sim.entities.digit import DigitFingertip

        world = shared_world(resources)
        module = world.fingertips.get(config.finger)
        if not isinstance(module, DigitFingertip):
            raise ConfigurationError(f"camera {name!r}: the {config.finger} fingertip is not a Digit; set "
                                     f"sim.fingertips.{config.finger}: digit")
        background = load_background(config.background) if config.background is not None else None
        return cls(name, world, prefixed(config.finger, module.camera), prefixed(config.finger, "gel"),
                   stream_mode=config.stream_mode, orientation=config.orientation, optics=module.optics,
                   background=background, seed=config.seed)

    @classmethod
    def on_bench(cls, bench: DigitBench, name: str = "digit", **kwargs: object) -> MujocoTactileCamera:
        """The camera of a Digit bench scene."""
        return cls(name, bench, "digit_camera", "gel", optics=bench.optics, **kwargs)  # type: ignore[arg-type]

    @property
    def mm_per_pixel(self) -> float:
        mode = self.stream_mode
        return self._optics.at_resolution(mode.width, mode.height).geometry.mm_per_pixel

    # -- rendering --------------------------------------------------------------------------
    def _connect(self) -> None:
        self._renderer = self._make_renderer(self.stream_mode, self.led_intensity)
        self._frame = None

    def _close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _make_renderer(self, mode: StreamMode, led: tuple[int, int, int]) -> DigitRenderer:
        optics = self._optics.at_resolution(mode.width, mode.height)  # vendor: rows = the width
        gain = tuple(g * c / self.spec.led_max for g, c in zip(optics.led_gain, led, strict=True))
        optics = dataclasses.replace(optics, led_gain=gain)  # type: ignore[arg-type]
        background = self._background
        if background is not None and background.shape[:2] != (optics.rows, optics.cols):
            background = np.asarray(cv2.resize(background, (optics.cols, optics.rows)), dtype=np.uint8)
        return DigitRenderer(self.scene.model, self._camera, optics, background, self._seed)

    def _touching(self) -> bool:
        data = self.scene.data
        n = data.ncon
        return bool(np.any((data.contact.geom1[:n] == self._gel) | (data.contact.geom2[:n] == self._gel)))

    def _read(self) -> CameraImage:
        fps = self.stream_mode.fps
        number = math.floor(self.scene.now() * fps + 1e-9)
        if self._frame is None or self._frame.frame_number != number:
            if self._renderer is None:
                raise ConfigurationError(f"{self.label} has no renderer; connect() first")
            image = self._renderer.render(self.scene.data, self._touching())
            if self.orientation == "raw":
                image = to_raw(image)
            self._frame = CameraImage(number / fps, self.name, image, self.stream_mode.name,
                                      frame_number=number)
        return self._frame

    def _set_stream_mode(self, mode: StreamMode) -> None:
        self._replace_renderer(mode, self.led_intensity)

    def _set_led_intensity(self, rgb: tuple[int, int, int]) -> None:
        self._replace_renderer(self.stream_mode, rgb)

    def _replace_renderer(self, mode: StreamMode, led: tuple[int, int, int]) -> None:
        renderer = self._make_renderer(mode, led)
        if self._renderer is not None:
            self._renderer.close()
        self._renderer, self._frame = renderer, None


def load_background(path: str | Path) -> Image:
    """A background image file as RGB uint8."""
    bgr = cv2.imread(str(path))
    if bgr is None:
        raise ConfigurationError(f"cannot read image {str(path)!r}")
    return np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8)
