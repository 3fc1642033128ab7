"""The adaptive demonstrator's one-sided rows for the full judge: the arrangement and the joint
margins enter a step only where they miss their aims (issue 39)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handsdk.demonstrations.demonstrator import (
    ARRANGEMENT_AIM,
    ARRANGEMENT_WEIGHT,
    MARGIN_AIM,
    AdaptiveDemonstrator,
    arrangement_rows,
)
from handsdk.sim.tasks import GraspMeasures
from handsdk.sim.tasks.grasp_judge import OPPOSITION_TOLERANCE, PINCH_AXIS_TOLERANCE, Arrangement
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")
REFERENCE = Arrangement((0.0, 0.6, 0.8), 160.0)


def grasp(tilt_deg: float = 0.0, opposition: float = 160.0, margins: tuple[float, ...] = (0.3,) * 8) -> GraspMeasures:
    a = math.radians(tilt_deg)
    axis = (math.sin(a), 0.6 * math.cos(a), 0.8 * math.cos(a))  # turned away from the reference about its normal
    return GraspMeasures(0.15, (0.001, 0.001), margins, Arrangement(axis, opposition), REFERENCE, 0.1)


def test_the_rows_measure_the_loss_the_tilt_and_the_margins() -> None:
    rows = arrangement_rows(grasp(tilt_deg=12.0, opposition=150.0, margins=(0.3,) * 7 + (0.01,)))
    assert rows is not None and rows.shape == (11,)
    assert rows[0] == pytest.approx(10.0)
    assert float(np.linalg.norm(rows[1:3])) == pytest.approx(12.0, abs=1e-6)
    assert rows[-1] == pytest.approx(0.01)
    assert arrangement_rows(grasp()) == pytest.approx(np.r_[0.0, 0.0, 0.0, [0.3] * 8])
    missing = GraspMeasures(0.15, (0.001, 0.001), (0.3,) * 8, None, REFERENCE, 0.1)
    assert arrangement_rows(missing) is None


def test_a_row_whose_aim_is_met_leaves_the_step_and_one_that_misses_asks_for_its_excess() -> None:
    d = AdaptiveDemonstrator(POSTURES, arrangement_weight=ARRANGEMENT_WEIGHT)
    w, wm = d.arrangement_weight, d.margin_weight
    within = grasp(tilt_deg=ARRANGEMENT_AIM * PINCH_AXIS_TOLERANCE - 1, opposition=160.0 - 1.0)
    rows = arrangement_rows(within)
    assert rows is not None
    error = np.r_[[0.001, 0.0, -0.001, 0.0, 0.05], [w] * 3 * rows[:3], wm * rows[3:]]
    wanted = d.wanted(error)
    assert np.array_equal(wanted[:4], error[:4]) and wanted[4] == 0.0  # more grip than the floor: no ask
    assert np.isnan(wanted[5:]).all()
    loss = OPPOSITION_TOLERANCE  # beyond the aim of half the tolerance
    off = arrangement_rows(grasp(tilt_deg=2 * PINCH_AXIS_TOLERANCE, opposition=160.0 - loss,
                                 margins=(0.3,) * 7 + (MARGIN_AIM / 2,)))
    assert off is not None
    error = np.r_[[0.0] * 4, -0.02, w * off[:3], wm * off[3:]]
    wanted = d.wanted(error)
    assert wanted[4] == pytest.approx(-0.02)
    assert wanted[5] == pytest.approx(w * (loss - ARRANGEMENT_AIM * OPPOSITION_TOLERANCE))
    assert float(np.linalg.norm(wanted[6:8])) == pytest.approx(w * (2 - ARRANGEMENT_AIM) * PINCH_AXIS_TOLERANCE)
    assert np.isnan(wanted[8:15]).all() and wanted[15] == pytest.approx(-wm * MARGIN_AIM / 2)


def test_by_default_the_objective_is_the_contacts_and_grip() -> None:
    d = AdaptiveDemonstrator(POSTURES)
    error = np.array([0.001, 0.0, 0.0, 0.0, 0.3])
    assert np.array_equal(d.wanted(error), [0.001, 0.0, 0.0, 0.0, 0.0])


class _FarOff:
    """Ground truth with the object far off the reference contacts and a firm grip."""

    def contacts(self) -> np.ndarray:
        return np.array([0.05, 0.0, 0.0, 0.0])

    def grip_force(self) -> float:
        return 10.0


@pytest.mark.parametrize("margin", [0.0, MARGIN_AIM])
def test_the_servos_joint_margin_keeps_its_targets_off_the_limits(margin: float) -> None:
    from types import SimpleNamespace

    from handsdk.demonstrations.demonstrator import GOAL_JOINTS, ContactServo, ServoGains, ServoReference
    from handsdk.hands import allegro

    steps = 50
    reference = ServoReference(np.zeros((steps, 4)), np.ones(steps), np.eye(4, 8))
    servo = ContactServo(_FarOff(), POSTURES, reference, ServoGains(gain=1.0, joint_margin=margin))  # type: ignore[arg-type]
    obs = SimpleNamespace(time=0.0)
    servo.reset(obs, -1.0)  # type: ignore[arg-type]
    for _ in range(steps):
        target = servo.step(obs).positions[GOAL_JOINTS]  # type: ignore[arg-type]
    lowest = float(np.min(target - allegro.LOWER[GOAL_JOINTS]))
    if margin:
        assert lowest >= margin - 1e-12  # the correction stops short of the limit
    else:
        assert lowest < 0  # the 0.6 rad correction drives index_0 past its limit
