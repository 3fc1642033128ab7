"""The Glove role, seed 000's mapping to the TWENDY-ONE, the simulated operator and glove replay."""

import h5py
import numpy as np
import pytest

from handsdk.hands import twendy_one as t1
from handsdk.interfaces import ProtocolError
from handsdk.interfaces.glove import CYBERGLOVE_22, Glove, GloveFrame, cyberglove_22
from handsdk.replay.glove import ReplayGlove, record_glove
from handsdk.sim.glove_operator import OperatorVariability, SimulatedOperator
from handsdk.teleop.twendy_glove import SEED000_MAPPING
from handsdk.testing.fakes import ManualClock
from handsdk.testing.glove import check_glove

HAND = t1.twendy_one_spec()
GLOVE = cyberglove_22()


def _goal():
    goal = np.array(t1.HOME)
    goal[t1.MOTOR_NAMES.index("index_mp1")] += 0.4
    goal[t1.MOTOR_NAMES.index("thumb_cm2")] += 0.3
    return goal


def _operator(clock, seed=0, **variability):
    return SimulatedOperator("glove", GLOVE, HAND, SEED000_MAPPING, t1.HOME, _goal(), 1.0, clock,
                             OperatorVariability(**variability), seed=seed)


def _frame(angles):
    raw = GLOVE.to_raw(np.asarray(angles))
    return GloveFrame(0.0, "g", raw, GLOVE.to_angles(raw))


def test_the_cyberglove_has_22_sensors_three_flexions_per_finger_and_four_abductions():
    assert len(CYBERGLOVE_22) == 22
    assert sum(n.endswith("_ab") for n in CYBERGLOVE_22) == 4


def test_the_mapping_follows_seed_000():
    w = SEED000_MAPPING.matrix(GLOVE, HAND)
    col = GLOVE.index
    row = t1.MOTOR_NAMES.index
    assert not w[:, col("index_dij")].any()  # the most distal index flexion is ignored
    assert w[row("thumb_cm2"), col("thumb_rotate")] and w[row("thumb_cm2"), col("thumb_ab")]
    assert w[row("thumb_cm1"), col("thumb_rotate")] and not w[row("thumb_cm1"), col("thumb_ab")]
    assert not w[row("middle_mp1")].any()  # only the index and thumb are driven
    angles = np.full(22, 0.3)
    angles[col("thumb_rotate")], angles[col("thumb_ab")] = 0.5, 0.2
    q = SEED000_MAPPING.targets(_frame(angles), GLOVE, HAND, t1.HOME)
    assert q[row("thumb_cm2")] == pytest.approx(0.7, abs=0.02)
    assert q[row("thumb_cm1")] == pytest.approx(0.5, abs=0.01)
    assert q[row("middle_mp1")] == t1.HOME[row("middle_mp1")]


def test_the_operator_reaches_the_goal_through_the_mapping_and_differs_from_trial_to_trial():
    clock = ManualClock()
    op = _operator(clock)
    ends = []
    with op:
        for _trial in range(3):
            op.new_trial()
            for _ in range(200):
                clock.tick()
            ends.append(SEED000_MAPPING.targets(op.read(), GLOVE, HAND, t1.HOME))
    driven = list(SEED000_MAPPING.driven(HAND))
    for end in ends:
        assert np.max(np.abs(end[driven] - _goal()[driven])) < 0.25
    assert np.max(np.abs(ends[0] - ends[1])) > 0.01  # a human never does it twice the same


def test_without_variability_the_operator_is_exact_up_to_the_glove_counts():
    clock = ManualClock()
    op = _operator(clock, delay_s=(0.0, 0.0), duration_jitter=0.0, goal_jitter=0.0, tremor=0.0)
    with op:
        clock.t = 2.0
        q = SEED000_MAPPING.targets(op.read(), GLOVE, HAND, t1.HOME)
    driven = list(SEED000_MAPPING.driven(HAND))
    assert np.max(np.abs(q[driven] - _goal()[driven])) < 2 * GLOVE.gain[0]


def test_glove_kit_passes_on_the_operator_and_on_replay(tmp_path):
    clock = ManualClock()
    check_glove(lambda: _operator(clock), advance=clock.tick)
    op = _operator(clock)
    with op:
        path = record_glove(op, tmp_path / "glove.h5", 50, clock.tick)
    replayed = ReplayGlove("glove", path)
    check_glove(lambda: replayed, advance=replayed.step)
    with ReplayGlove("glove", path) as again, h5py.File(path, "r") as f:
        np.testing.assert_array_equal(again.read().raw, f["streams/glove/glove/raw"][0])


class _BadGlove(Glove):
    backend = "bad"

    def _read(self):
        return 0.0, np.zeros(22)


def test_bytes_outside_the_glove_range_are_a_protocol_error():
    with _BadGlove("g", GLOVE) as glove, pytest.raises(ProtocolError, match="1..255"):
        glove.read()
