"""Contact perception on drawn images: the principal axes, the centre rule, strength, errors."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.interfaces.errors import ConfigurationError
from handsdk.tactile.digit_contact import DigitContactEstimator, GelGeometry

ROWS, COLS = 320, 240
GEOMETRY = GelGeometry(0.08)


def _reference() -> np.ndarray:
    ref = np.full((ROWS, COLS, 3), 120, np.uint8)
    ref[:, :, 0] = np.linspace(80, 160, COLS).astype(np.uint8)[None, :]  # uneven, like LEDs
    return ref


def _with_line(ref: np.ndarray, x_mm: float, y_mm: float, angle: float, width_px: int = 30,
               delta: int = 40) -> np.ndarray:
    """``ref`` brightened along a long band through (x, y) mm at ``angle``."""
    mask = np.zeros(ref.shape[:2], np.uint8)
    cx = (COLS - 1) / 2 + x_mm / GEOMETRY.mm_per_pixel
    cy = (ROWS - 1) / 2 + y_mm / GEOMETRY.mm_per_pixel
    ux, uy = math.cos(angle), math.sin(angle)
    shift = 4  # sub-pixel line ends
    p0 = (round((cx - 500 * ux) * 2**shift), round((cy - 500 * uy) * 2**shift))
    p1 = (round((cx + 500 * ux) * 2**shift), round((cy + 500 * uy) * 2**shift))
    cv2.line(mask, p0, p1, 255, width_px, lineType=cv2.LINE_AA, shift=shift)
    out = ref.astype(np.int16) + (mask[:, :, None] > 127) * delta
    return np.clip(out, 0, 255).astype(np.uint8)


@settings(max_examples=60, deadline=None)
@given(angle=st.floats(-1.55, 1.55), offset=st.floats(-4.0, 4.0))
def test_a_line_contact_gives_its_angle_and_the_point_nearest_the_centre(angle: float, offset: float) -> None:
    nx, ny = -math.sin(angle), math.cos(angle)
    est = DigitContactEstimator(_reference(), GEOMETRY, smoothing=1)
    c = est.estimate(_with_line(_reference(), offset * nx, offset * ny, angle))
    assert c.in_contact
    assert abs((c.angle - angle + math.pi / 2) % math.pi - math.pi / 2) < math.radians(0.5)
    assert math.hypot(c.x - offset * nx, c.y - offset * ny) < 0.1  # the foot point, mm


def test_a_blob_inside_the_window_gives_its_centroid() -> None:
    ref = _reference()
    frame = ref.copy()
    cv2.ellipse(frame, (150, 140), (30, 12), 20.0, 0, 360, (255, 255, 255), -1)
    c = DigitContactEstimator(ref, GEOMETRY).estimate(frame)
    assert c.x == pytest.approx((150 - (COLS - 1) / 2) * 0.08, abs=0.05)
    assert c.y == pytest.approx((140 - (ROWS - 1) / 2) * 0.08, abs=0.05)
    assert math.degrees(c.angle) == pytest.approx(20.0, abs=1.0)
    assert c.major > c.minor > 0


def test_strength_is_the_mean_absolute_difference_and_decides_the_grasp() -> None:
    ref = _reference()
    darker = (ref.astype(np.int16) - 3).clip(0).astype(np.uint8)
    c = DigitContactEstimator(ref, GEOMETRY, smoothing=1).estimate(darker)
    assert c.strength == pytest.approx(3.0)  # no uint8 wrap-around
    assert c.grasped and not c.in_contact  # strong overall, under the per-pixel threshold
    assert c.as_array().tolist() == [c.strength, 0.0, 0.0, 0.0]
    assert not DigitContactEstimator(ref, GEOMETRY).estimate(ref).grasped


def test_noise_alone_is_no_contact_and_no_grasp() -> None:
    rng = np.random.default_rng(0)
    ref = _reference()
    noisy = (ref + rng.normal(0, 3, ref.shape)).clip(0, 255).astype(np.uint8)
    c = DigitContactEstimator(ref, GEOMETRY).estimate(noisy)
    assert not c.in_contact and not c.grasped


def test_the_real_digit_scale_follows_the_resolution() -> None:
    assert GelGeometry.real_digit((320, 240, 3)).mm_per_pixel == pytest.approx(0.0487)
    assert GelGeometry.real_digit((640, 480, 3)).mm_per_pixel == pytest.approx(0.0487 / 2)


def test_bad_frames_and_settings_are_configuration_errors() -> None:
    est = DigitContactEstimator(_reference(), GEOMETRY)
    with pytest.raises(ConfigurationError, match="does not match"):
        est.estimate(np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ConfigurationError, match="uint8"):
        DigitContactEstimator(np.zeros((4, 4)), GEOMETRY)
    with pytest.raises(ConfigurationError):
        DigitContactEstimator(_reference(), GEOMETRY, window="square")  # type: ignore[arg-type]
