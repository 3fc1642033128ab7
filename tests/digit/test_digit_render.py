"""The simulated Digit: the image shows the contact the physics has, and perception reads it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.digit_bench import SPHERE_RADIUS, DigitBench
from handsdk.sim.digit_render import DigitOptics, GelShader
from handsdk.tactile.digit_contact import GRASP_STRENGTH, DigitContactEstimator


@pytest.fixture(scope="module")
def stick() -> DigitBench:
    return DigitBench("stick", seed=1)


@pytest.mark.parametrize("shape", ["stick", "sphere", "edge"])
def test_the_rendered_indentation_is_the_physics_penetration(shape: str) -> None:
    bench = DigitBench(shape)  # type: ignore[arg-type]
    try:
        for force in (0.3, 1.0, 2.5):
            truth = bench.press(0.001, -0.002, 0.4, force)
            assert truth.force == pytest.approx(force, rel=0.02)
            assert truth.penetration > 0
            assert float(bench.indentation().max()) == pytest.approx(truth.penetration, abs=1e-6)
        bench.place(force=0.0)
        bench.tick(0.3)
        assert not bench.touching() and not bench.indentation().any()
    finally:
        bench.close()


def test_the_sphere_footprint_in_the_image_is_the_physics_contact() -> None:
    bench = DigitBench("sphere")
    try:
        truth = bench.press(0.002, 0.003, 0.0, 1.5)
        h = bench.indentation()
        p = bench.optics.metres_per_pixel
        rows, cols = np.nonzero(h > 0)
        cx = (cols.mean() + 0.5 - bench.optics.cols / 2) * p
        cy = (rows.mean() + 0.5 - bench.optics.rows / 2) * p
        assert (cx, cy) == pytest.approx((0.002, 0.003), abs=p / 4)
        d, r = truth.penetration, SPHERE_RADIUS
        radius = math.sqrt(2 * r * d - d * d)
        assert math.sqrt(rows.size / math.pi) * p == pytest.approx(radius, abs=p)
    finally:
        bench.close()


def test_perception_matches_the_ground_truth_over_random_stick_poses_and_forces(stick: DigitBench) -> None:
    """Centre within 0.1 mm, angle within 1 degree, grasp iff pressed (seed 003's 1.8)."""
    stick.press(force=0.0)
    reference = stick.render()
    estimator = DigitContactEstimator(reference, stick.optics.geometry)
    rng = np.random.default_rng(7)
    for _ in range(25):
        x, y = rng.uniform(-0.004, 0.004, 2)
        angle, force = rng.uniform(-math.pi / 2, math.pi / 2), rng.uniform(0.5, 3.0)
        truth = stick.press(x, y, angle, force)
        contact = estimator.estimate(stick.render())
        normal = np.array([-math.sin(truth.angle), math.cos(truth.angle)])
        foot = (np.array([truth.x, truth.y]) @ normal) * normal * 1e3  # mm: the axis nearest the centre
        assert math.hypot(contact.x - foot[0], contact.y - foot[1]) < 0.1
        assert abs((contact.angle - truth.angle + math.pi / 2) % math.pi - math.pi / 2) < math.radians(1.0)
        assert contact.grasped and contact.strength >= GRASP_STRENGTH
    stick.press(force=0.0)
    for _ in range(10):
        contact = estimator.estimate(stick.render())
        assert not contact.grasped and not contact.in_contact


def test_strength_grows_with_force(stick: DigitBench) -> None:
    stick.press(force=0.0)
    estimator = DigitContactEstimator(stick.render(), stick.optics.geometry)
    strengths = []
    for force in (0.2, 0.6, 1.2, 2.4):
        stick.press(0.0, 0.001, 0.3, force)
        strengths.append(estimator.estimate(stick.render()).strength)
    assert strengths == sorted(strengths)


def test_noise_and_blur_switch_off_and_a_real_background_is_kept() -> None:
    quiet = DigitOptics(noise_std=0.0, blur=0)
    shader = GelShader(quiet)
    assert np.array_equal(shader.no_contact(), shader.no_contact())
    background = np.full((320, 240, 3), 90, np.uint8)
    painted = GelShader(quiet, background=background)
    assert np.array_equal(painted.no_contact(), background)
    dent = np.zeros((320, 240), np.float32)
    dent[150:170, 100:140] = 3e-4
    assert not np.array_equal(painted.shade(dent), background)
    noisy = GelShader(DigitOptics())
    assert not np.array_equal(noisy.no_contact(), noisy.no_contact())
    with pytest.raises(ConfigurationError):
        GelShader(quiet, background=np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(ConfigurationError):
        shader.shade(np.zeros((10, 10), np.float32))
