"""The simulated Digit image: a depth render from inside the gel, shaded by the three LEDs.

A frame is made in three steps, after TACTO's recipe (``reference/tactile.md`` §2.2), with
MuJoCo's renderer in place of pyrender:

1. :class:`GelDepthCamera` renders depth from a camera inside the gel (the gel and housing in a
   geom group the camera does not draw) and turns it into the membrane's indentation: where an
   object is nearer than the gel's outer surface it has pushed the membrane in, by exactly the
   physics' penetration (the image and the contact are the same geometry);
2. :class:`GelShader` shades the indented membrane as the camera sees it, lit from behind by the
   Digit's red, green and blue LEDs (Lambertian, near point lights with inverse-square falloff;
   light directions and falloff taken at the flat gel, the slope of the membrane doing the rest,
   which is what makes a GelSight-type image), over a background: the flat gel's own shading,
   or a real no-contact frame (TACTO's ``real background + sim difference``);
3. the sensor: a Gaussian blur and Gaussian noise.

Geometry and lights are TACTO's published Digit (:class:`DigitOptics`). The image is in the
vendor's orientation (320 rows along the gel's 30 mm, 240 columns), as TACTO renders it and as
``digit-interface`` returns frames. Gel frame: x along the columns, y along the rows (down), z out
of the gel; the camera sits on -z.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import cv2
import mujoco
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError
from handsdk.tactile.digit_contact import GelGeometry

Image = npt.NDArray[np.uint8]
Map = npt.NDArray[np.float32]

_NOISE_BANK = 4  # noise fields drawn once per shader
ROUND_SLICES = 128  # slices and stacks of round geoms in the tactile camera's context
HIDDEN_GROUP = 3  # geom group of the gel and housing: drawn by no tactile camera (nor by default)
VISUAL_GROUP = 2  # their drawn-only skin: default renders show it, tactile cameras do not


@dataclass(frozen=True)
class DigitOptics:
    """The simulated Digit's geometry, lights and sensor effects.

    Defaults are TACTO's ``config_digit.yml`` (facebookresearch/tacto @ 8297a05) unless marked:
    the camera 22 mm behind the gel's outer surface (camera at x 0, gel origin at x 0.022), a
    60 degree vertical field of view, a 20 x 30 mm gel, the R, G, B LEDs in a plane 17 mm behind
    the gel (lights origin x 0.005) on a 20 mm circle at 30, 150 and 270 degrees, deformation up
    to 5 mm, the 7 px blur of its background calibration; 320 x 240 pixels as its DIGIT demos.

    ``noise_std`` is ours (counts, 0-255): TACTO's 7 would by itself give a mean absolute
    difference of about 8 between two frames, over seed 003's grasp threshold of 1.8, so a real
    Digit must be quieter than that. ``membrane_sigma`` (ours) spreads the indentation over the
    membrane as an elastomer does around a contact. ``led_gain`` and ``ambient`` (ours) set the
    background's brightness, ``contrast`` (ours; TACTO scales its difference image by 0.5 on a
    real background) how strongly a contact shows on it: the LEDs behind a Digit's diffuser
    light the gel more evenly than bare point lights would, so the background varies less
    than the slope-driven contact shading.
    """

    camera_to_gel: float = 0.022  # m
    fovy: float = 60.0  # degrees, along the rows
    gel_size: tuple[float, float] = (0.020, 0.030)  # m, (columns, rows)
    gel_thickness: float = 0.005  # m, ours; deformation is clipped at it (TACTO max 5 mm)
    light_depth: float = 0.017  # m behind the gel surface
    light_radius: float = 0.020  # m
    light_angles: tuple[float, float, float] = (30.0, 150.0, 270.0)  # degrees, R, G, B
    rows: int = 320
    cols: int = 240
    blur: int = 7  # px, odd (0: none)
    noise_std: float = 2.0  # counts
    membrane_sigma: float = 0.25e-3  # m
    led_gain: tuple[float, float, float] = (220.0, 220.0, 220.0)  # counts at unit irradiance
    ambient: tuple[float, float, float] = (40.0, 40.0, 40.0)  # counts
    contrast: float = 3.0  # gain of the contact's shading over the background's

    @property
    def focal_px(self) -> float:
        return self.rows / 2.0 / math.tan(math.radians(self.fovy) / 2.0)

    @property
    def metres_per_pixel(self) -> float:
        """At the gel's outer surface."""
        return self.camera_to_gel / self.focal_px

    @property
    def geometry(self) -> GelGeometry:
        """What perception needs to put its centre in mm on this gel."""
        return GelGeometry(self.metres_per_pixel * 1e3)

    def at_resolution(self, rows: int, cols: int) -> DigitOptics:
        """The same optics imaged at another size (a VGA stream: 640 x 480)."""
        scale = rows / self.rows
        return dataclasses.replace(self, rows=rows, cols=cols, blur=_odd(self.blur * scale))


def _f32(array: object) -> Map:
    return np.asarray(array, dtype=np.float32)


def _odd(n: float) -> int:
    k = round(n)
    return k + 1 if k > 0 and k % 2 == 0 else k


@dataclass
class _Light:
    """One LED's per-pixel terms at the flat gel: falloff times the unit vector to the LED."""

    ax: Map
    ay: Map
    az: Map


@dataclass
class GelShader:
    """Indentation map (m, (rows, cols)) -> RGB uint8 Digit image.

    Args:
        optics: geometry, lights and sensor effects.
        background: a real no-contact frame (rows, cols, 3) uint8 to paint the difference on;
            default: the flat gel's own shading.
        seed: of the sensor noise.
    """

    optics: DigitOptics = field(default_factory=DigitOptics)
    background: Image | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        o = self.optics
        if self.background is not None and self.background.shape != (o.rows, o.cols, 3):
            raise ConfigurationError(f"background {self.background.shape} is not ({o.rows}, {o.cols}, 3)")
        p = o.metres_per_pixel
        x = ((np.arange(o.cols) + 0.5 - o.cols / 2.0) * p).astype(np.float32)[None, :]
        y = ((np.arange(o.rows) + 0.5 - o.rows / 2.0) * p).astype(np.float32)[:, None]
        self._lights = []
        for angle in o.light_angles:
            # LED position in the gel frame (y down the rows); vector from each gel point to it.
            lx = o.light_radius * math.cos(math.radians(angle))
            ly = -o.light_radius * math.sin(math.radians(angle))
            vx, vy = lx - x, ly - y
            vz = np.float32(-o.light_depth)
            r2 = vx * vx + vy * vy + vz * vz
            falloff = (o.light_depth ** 2) / r2  # 1 straight behind the gel at the LED's depth
            inv = falloff / np.sqrt(r2)
            # the membrane faces -z (towards the camera and LEDs): the unit vector's -z part lights it
            self._lights.append(_Light((vx * inv).astype(np.float32), (vy * inv).astype(np.float32),
                                       np.broadcast_to(-vz * inv, (o.rows, o.cols)).astype(np.float32)))
        self._gain = np.array(o.led_gain, np.float32)
        self._ambient = np.array(o.ambient, np.float32)
        self._rng = np.random.default_rng(self.seed)
        self._bank: Map | None = None
        self._sigma_px = o.membrane_sigma / p
        flat = self._irradiance(np.zeros((o.rows, o.cols), np.float32))
        background = self._ambient + flat * self._gain if self.background is None else \
            self.background.astype(np.float32)
        self._contact_gain = self._gain * np.float32(o.contrast)
        base = background - flat * self._contact_gain  # + irradiance x gain = the frame
        self._base_planes = [np.ascontiguousarray(base[:, :, c]) for c in range(3)]
        self.static = self._sensor(background, noise=False)

    def _irradiance(self, indentation: Map, gain: npt.NDArray[np.float32] | None = None,
                    base: list[Map] | None = None) -> Map:
        """(rows, cols, 3) irradiance of the membrane indented by ``indentation`` (m); with
        ``gain`` and ``base``, ``base + gain x irradiance`` per channel (in place, no copies)."""
        o = self.optics
        p = o.metres_per_pixel
        h = indentation
        if self._sigma_px > 0 and indentation.any():
            h = _f32(cv2.GaussianBlur(indentation, (0, 0), self._sigma_px))
        # membrane at z = -h (pushed towards the camera); its normal towards the camera is
        # -(dh/dx, dh/dy, 1) / g; irradiance = falloff * max(0, n . l).
        hx = _f32(cv2.Sobel(h, cv2.CV_32F, 1, 0, ksize=1, scale=1.0 / (2.0 * p)))
        hy = _f32(cv2.Sobel(h, cv2.CV_32F, 0, 1, ksize=1, scale=1.0 / (2.0 * p)))
        inv_g = hx * hx
        inv_g += hy * hy
        inv_g += 1.0
        np.sqrt(inv_g, out=inv_g)
        np.reciprocal(inv_g, out=inv_g)
        channels = []
        for c, light in enumerate(self._lights):
            e = hx * light.ax
            e += hy * light.ay
            np.subtract(light.az, e, out=e)
            np.maximum(e, 0.0, out=e)
            e *= inv_g
            if gain is not None and base is not None:
                e *= gain[c]
                e += base[c]
            channels.append(e)
        return _f32(cv2.merge(channels))

    def _noise(self) -> Map:
        """A fresh (rows, cols, 3) noise field: a random window of a bank drawn once, twice as
        tall as a frame (drawing 230 000 normals per frame would cost more than the shading)."""
        rows = self.optics.rows
        if self._bank is None:
            shape = (_NOISE_BANK, 2 * rows, self.optics.cols, 3)
            self._bank = self._rng.standard_normal(shape, dtype=np.float32) * np.float32(self.optics.noise_std)
        k, start = self._rng.integers(_NOISE_BANK), self._rng.integers(rows)
        return self._bank[k, start:start + rows]

    def _sensor(self, linear: Map, noise: bool = True) -> Image:
        o = self.optics
        if o.blur > 1:
            linear = _f32(cv2.GaussianBlur(linear, (o.blur, o.blur), 0))
        if noise and o.noise_std > 0:
            linear = linear + self._noise()
        np.clip(linear, 0.0, 255.0, out=linear)
        return linear.astype(np.uint8)

    def shade(self, indentation: Map) -> Image:
        """The Digit image of a membrane indented by ``indentation`` (m, >= 0, (rows, cols))."""
        o = self.optics
        if indentation.shape != (o.rows, o.cols):
            raise ConfigurationError(f"indentation map {indentation.shape} is not ({o.rows}, {o.cols})")
        if not indentation.any():
            return self.no_contact()
        return self._sensor(self._irradiance(indentation, self._contact_gain, self._base_planes))

    def no_contact(self) -> Image:
        """The untouched gel: the background and fresh noise."""
        o = self.optics
        if o.noise_std <= 0:
            return self.static.copy()
        noisy = self.static + self._noise()
        np.clip(noisy, 0.0, 255.0, out=noisy)
        return noisy.astype(np.uint8)


class GelDepthCamera:
    """Depth from a MuJoCo camera inside the gel -> the membrane's indentation (m).

    The camera must look along the gel's outward normal from ``optics.camera_to_gel`` behind its
    outer surface, the gel and housing geoms must be in :data:`HIDDEN_GROUP` and anything drawn
    in their place in :data:`VISUAL_GROUP`; the camera draws neither group.
    """

    def __init__(self, model: mujoco.MjModel, camera: str, optics: DigitOptics) -> None:
        self.optics = optics
        znear = float(model.vis.map.znear * model.stat.extent)
        if znear >= optics.camera_to_gel - optics.gel_thickness:
            raise ConfigurationError(
                f"the model's near clipping plane ({znear * 1e3:.1f} mm = visual.map.znear x extent) is "
                f"beyond the gel ({(optics.camera_to_gel - optics.gel_thickness) * 1e3:.1f} mm from its "
                "camera): lower visual.map.znear")
        if model.vis.global_.offheight < optics.rows or model.vis.global_.offwidth < optics.cols:
            raise ConfigurationError(f"the model's offscreen buffer ({model.vis.global_.offwidth}x"
                                     f"{model.vis.global_.offheight}) is smaller than the Digit image "
                                     f"({optics.cols}x{optics.rows}): raise visual.global offwidth/offheight")
        self.camera_id = model.camera(camera).id
        # MuJoCo draws round geoms as meshes it makes with each rendering context: fine enough
        # here that a sphere's or a stick's outline is within a few micrometres of its shape
        quality = model.vis.quality
        quality.numslices, quality.numstacks = max(quality.numslices, ROUND_SLICES), max(quality.numstacks, ROUND_SLICES)
        self._renderer = mujoco.Renderer(model, optics.rows, optics.cols)
        self._renderer.enable_depth_rendering()
        self._option = mujoco.MjvOption()
        self._option.geomgroup[HIDDEN_GROUP] = 0
        self._option.geomgroup[VISUAL_GROUP] = 0
        self._depth = np.empty((optics.rows, optics.cols), np.float32)

    def indentation(self, data: mujoco.MjData) -> Map:
        """(rows, cols) float32 m that objects push the membrane in (0 where nothing touches)."""
        self._renderer.update_scene(data, camera=self.camera_id, scene_option=self._option)
        depth = self._renderer.render(out=self._depth)
        h = _f32(np.float32(self.optics.camera_to_gel) - depth)
        np.clip(h, 0.0, self.optics.gel_thickness, out=h)
        return h

    def close(self) -> None:
        self._renderer.close()


class DigitRenderer:
    """Digit frames of a MuJoCo scene: :class:`GelDepthCamera` then :class:`GelShader`.

    ``touching`` (optional) says whether anything touches the gel now; when it says no, the
    frame is the background with fresh noise and nothing is rendered (as TACTO does).
    """

    def __init__(self, model: mujoco.MjModel, camera: str, optics: DigitOptics | None = None,
                 background: Image | None = None, seed: int = 0) -> None:
        self.optics = optics or DigitOptics()
        self.depth = GelDepthCamera(model, camera, self.optics)
        self.shader = GelShader(self.optics, background, seed)

    def render(self, data: mujoco.MjData, touching: bool = True) -> Image:
        if not touching:
            return self.shader.no_contact()
        return self.shader.shade(self.depth.indentation(data))

    def close(self) -> None:
        self.depth.close()
