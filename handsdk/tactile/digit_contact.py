"""Contact perception on a Digit image: strength ``s``, centre ``(x, y)`` in mm, angle ``theta``.

Seed 003 Sec. 3.2: the difference from a no-contact reference frame, thresholded on its absolute
value, is the contact region; the principal axes of that region give the contact centre and the
object's angle; ``s``, the mean absolute difference over every pixel and colour channel, is the
contact strength, and ``s >= 1.8`` tells a grasp from no grasp. No depth reconstruction, so no
per-sensor calibration beyond the reference frame and the gel's scale.

Choices that the seed leaves open, and ours:

* the per-pixel value thresholded is the mean over the channels of ``|frame - reference|`` with
  threshold 12 (0-255 scale) and at least 50 pixels for a contact, as the Stick Roller code does
  (``reference/tactile.md`` §3.1);
* both frames are box-filtered (``smoothing`` px) first: sensor noise would otherwise add its own
  mean absolute value to ``s``;
* the region is looked for inside a disc centred on the image (``window="disc"``, the inscribed
  circle). A line contact (a stick, an edge) crosses the whole gel and is cut by the window: a
  disc cuts it symmetrically about the normal through the gel centre, so the principal axes are
  the stick's (a rectangular window biases the angle of an oblique stick by up to about 1
  degree). How far such a region reaches along its axis is the window's doing, not the
  contact's, so for a region that reaches the window's rim the centre is the point of its axis
  nearest the gel centre (the contact point that rolling a stick moves); a region inside the
  window keeps its centroid. ``window="full"`` uses every pixel and always the centroid.

Coordinates: x along the image columns (right), y along the rows (down), both in mm from the
image centre on the gel; ``theta`` in (-pi/2, pi/2] from +x towards +y (the axis has no sign).
One 240x320 frame takes well under a millisecond (``benchmarks/bench_digit.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import cv2
import numpy as np
import numpy.typing as npt

from handsdk.interfaces.errors import ConfigurationError

if TYPE_CHECKING:
    from handsdk.interfaces.camera import TactileCamera

GRASP_STRENGTH = 1.8  # seed 003 Sec. 3.2: s above it is a grasp
PIXEL_THRESHOLD = 12.0  # Stick Roller: channel mean of |diff| (0-255) marking a contact pixel
MIN_CONTACT_PIXELS = 50  # Stick Roller: fewer pixels is no contact
# Stick Roller's launch file: 0.0487 mm per pixel on a real Digit at QVGA (reference §3.1).
DIGIT_QVGA_MM_PER_PIXEL = 0.0487

Image = npt.NDArray[np.uint8]


@dataclass(frozen=True)
class GelGeometry:
    """How image pixels map to the gel: ``mm_per_pixel`` at the image's own resolution."""

    mm_per_pixel: float

    @classmethod
    def real_digit(cls, image_shape: tuple[int, ...]) -> GelGeometry:
        """A real Digit at any stream resolution (the published QVGA scale, rescaled)."""
        return cls(DIGIT_QVGA_MM_PER_PIXEL * 320.0 / max(image_shape[:2]))


@dataclass(frozen=True)
class DigitContact:
    """The tactile state ``(s, x, y, theta)`` of one frame.

    Attributes:
        strength: s, mean |frame - reference| over pixels and channels (0-255 scale).
        x, y: mm, contact centre from the image centre (0, 0 without contact).
        angle: rad, the contact's long axis (0 without contact).
        n_pixels: pixels in the contact region.
        major, minor: mm, standard deviations of the region along and across its axis.
        grasped: ``strength >= grasp_strength`` (seed: 1.8).
    """

    strength: float
    x: float
    y: float
    angle: float
    n_pixels: int
    major: float
    minor: float
    grasped: bool

    @property
    def in_contact(self) -> bool:
        """A contact region was found (its centre and angle mean something)."""
        return self.n_pixels > 0

    def as_array(self) -> npt.NDArray[np.float64]:
        """``(s, x, y, theta)`` as the seed's dynamics model takes it."""
        return np.array([self.strength, self.x, self.y, self.angle])


class DigitContactEstimator:
    """Turns frames into :class:`DigitContact` against one reference frame.

    Args:
        reference: (H, W, 3) uint8 no-contact frame, in the orientation of the frames to come.
        geometry: the gel's scale; default: a real Digit's at this resolution.
        threshold: per-pixel contact threshold on the channel mean of |diff| (0-255).
        grasp_strength: s at and above which a frame is a grasp.
        smoothing: box filter size (px) applied to both frames; 1 turns it off.
        window: ``"disc"`` (the inscribed circle) or ``"full"`` (every pixel).
        min_pixels: fewer contact pixels than this is no contact.
    """

    def __init__(self, reference: Image, geometry: GelGeometry | None = None, *,
                 threshold: float = PIXEL_THRESHOLD, grasp_strength: float = GRASP_STRENGTH,
                 smoothing: int = 5, window: Literal["disc", "full"] = "disc",
                 min_pixels: int = MIN_CONTACT_PIXELS) -> None:
        reference = np.asarray(reference)
        if reference.ndim != 3 or reference.shape[2] != 3 or reference.dtype != np.uint8:
            raise ConfigurationError(f"reference frame must be (H, W, 3) uint8, got {reference.shape} "
                                     f"{reference.dtype}")
        if smoothing < 1 or threshold <= 0 or min_pixels < 1:
            raise ConfigurationError("smoothing and min_pixels must be >= 1, threshold > 0")
        if window not in ("disc", "full"):
            raise ConfigurationError(f"window must be 'disc' or 'full', not {window!r}")
        self.shape = reference.shape
        self.geometry = geometry or GelGeometry.real_digit(reference.shape)
        self.threshold, self.grasp_strength, self.min_pixels = threshold, grasp_strength, min_pixels
        self._ksize = (smoothing, smoothing)
        self._reference = self._smooth(reference)
        h, w = reference.shape[:2]
        self._centre = ((w - 1) / 2.0, (h - 1) / 2.0)
        self._window: Image | None = None
        if window == "disc":
            rows, cols = np.ogrid[:h, :w]
            inside = (cols - self._centre[0]) ** 2 + (rows - self._centre[1]) ** 2 <= (min(h, w) / 2.0) ** 2
            self._window = np.where(inside, 255, 0).astype(np.uint8)
        # the window's rim (3 px): a region that reaches it is cut by the window
        self._rim: Image | None = None
        if self._window is not None:
            eroded = cv2.erode(self._window, np.ones((7, 7), np.uint8))
            self._rim = np.asarray(cv2.subtract(self._window, eroded), dtype=np.uint8)
        self._stretch = min(h, w) / 4.0  # px either side of the centre along a cut contact
        self._diff = np.empty_like(reference)
        self._third = np.full((1, 3), 1.0 / 3.0, np.float32)

    @classmethod
    def for_camera(cls, camera: TactileCamera, **options: Any) -> DigitContactEstimator:
        """An estimator against ``camera``'s reference frame, at its gel scale (a real Digit's
        where the camera does not know it)."""
        reference = np.array(camera.reference.image)
        scale = camera.mm_per_pixel
        geometry = GelGeometry(scale) if scale is not None else GelGeometry.real_digit(reference.shape)
        return cls(reference, geometry, **options)

    def _smooth(self, image: Image) -> Image:
        return image if self._ksize[0] == 1 else np.asarray(cv2.blur(image, self._ksize), dtype=np.uint8)

    def estimate(self, image: Image) -> DigitContact:
        """The tactile state of ``image`` (same shape and orientation as the reference)."""
        if image.shape != self.shape or image.dtype != np.uint8:
            raise ConfigurationError(f"frame {image.shape} {image.dtype} does not match the reference "
                                     f"{self.shape} uint8")
        diff = cv2.absdiff(self._smooth(image), self._reference, dst=self._diff)
        strength = float(sum(cv2.mean(diff)[:3]) / 3.0)
        total = cv2.transform(diff, self._third)  # (H, W) uint8: the channel mean, rounded
        mask: Image = np.asarray(cv2.threshold(total, self.threshold, 255, cv2.THRESH_BINARY)[1], dtype=np.uint8)
        if self._window is not None:
            mask = np.asarray(cv2.bitwise_and(mask, self._window), dtype=np.uint8)
        m = cv2.moments(mask, binaryImage=True)
        n = round(m["m00"])
        grasped = strength >= self.grasp_strength
        if n < self.min_pixels:
            return DigitContact(strength, 0.0, 0.0, 0.0, 0, 0.0, 0.0, grasped)
        cx, cy = m["m10"] / m["m00"] - self._centre[0], m["m01"] / m["m00"] - self._centre[1]
        a, b, c = m["mu20"] / m["m00"], m["mu11"] / m["m00"], m["mu02"] / m["m00"]
        angle = 0.5 * math.atan2(2.0 * b, a - c)
        if angle <= -math.pi / 2:
            angle += math.pi
        spread = math.hypot(0.5 * (a - c), b)
        major, minor = 0.5 * (a + c) + spread, max(0.0, 0.5 * (a + c) - spread)
        if self._rim is not None and cv2.countNonZero(cv2.bitwise_and(mask, self._rim)):
            cx, cy = self._line_centre(mask, angle)
        scale = self.geometry.mm_per_pixel
        return DigitContact(strength, cx * scale, cy * scale, angle, n, math.sqrt(major) * scale,
                            math.sqrt(minor) * scale, grasped)

    def _line_centre(self, mask: Image, angle: float) -> tuple[float, float]:
        """Centre (px from the window centre) of a contact the window cuts: the point of its
        axis nearest the window centre, the axis placed by the region's centroid within a
        stretch of equal length on every line along it (so the disc's longer chords near its
        centre do not pull the axis towards the centre)."""
        ux, uy = math.cos(angle), math.sin(angle)
        cx, cy = self._centre
        far = float(sum(mask.shape))
        corners = [(cx + a * ux - b * uy, cy + a * uy + b * ux)
                   for a, b in ((-self._stretch, -far), (self._stretch, -far), (self._stretch, far),
                                (-self._stretch, far))]
        stretch = np.zeros_like(mask)
        cv2.fillConvexPoly(stretch, np.round(np.array(corners) * 16).astype(np.int32), 255, shift=4)
        m = cv2.moments(cv2.bitwise_and(mask, stretch), binaryImage=True)
        if m["m00"] == 0:
            m = cv2.moments(mask, binaryImage=True)
        offset = (m["m01"] / m["m00"] - cy) * ux - (m["m10"] / m["m00"] - cx) * uy  # across the axis
        return -offset * uy, offset * ux
