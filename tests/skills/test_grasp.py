"""The Grasp skill over the interfaces alone: on a rig of in-memory devices with no physics, on a
replayed recording and on the MuJoCo rig (over the Allegro's CAN driver too: every episode of
tests/drivers/test_allegro_can_sil.py starts with it)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest

from handsdk.backends import RigResources
from handsdk.config import parse_rig_config, seed_rig_config
from handsdk.hands.allegro import CLOSING_JOINTS
from handsdk.interfaces import ConfigurationError, DeviceTimeoutError, RawTactile, TactileArray
from handsdk.layouts import load_layout
from handsdk.rig import Rig
from handsdk.sim.tasks import PinchTask, world_of
from handsdk.skills import Grasp
from handsdk.skills.grasp import PRESS_STEP, PRESS_STEPS, ReleasingStage
from handsdk.skills.postures import load_postures
from handsdk.testing.fakes import FakeHand, FakeStage

POSTURES = load_postures("sphere_40")


class SteppedTime:
    """A rig's clock and timebase that a tick advances by one period, at once."""

    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def tick(self, period: float) -> None:
        self.t += period


class SpringPad(TactileArray):
    """A fingertip that touches the object once its closing joint passes ``touch`` rad and then
    reads ``stiffness`` N per rad further, spread over its taxels."""

    backend: ClassVar[str] = "spring"

    def __init__(self, name: str, hand: FakeHand, joint: int, touch: float, stiffness: float = 30.0,
                 **kwargs: Any) -> None:
        super().__init__(name, load_layout("seed_fingertip_24"), **kwargs)
        self.hand, self.joint, self.touch, self.stiffness = hand, joint, touch, stiffness

    def _read(self) -> RawTactile:
        pressed = max(0.0, float(self.hand.read().positions[self.joint]) - self.touch)
        forces = np.zeros((self.layout.n_taxels, 3))
        forces[:, 2] = self.stiffness * pressed / self.layout.n_taxels
        counts = self.layout.rest_counts + forces * self.layout.counts_per_newton
        return RawTactile(self.clock.now(), counts, forces=forces)


def fake_rig(index_touch: float, thumb_touch: float) -> Rig:
    """A hand that goes where it is told, a spring pad on index and thumb, a stage that cannot let go."""
    time = SteppedTime()
    config = parse_rig_config(seed_rig_config())
    hand = FakeHand(clock=time)
    devices = {("hand", ""): hand,
               ("tactile", "index"): SpringPad("index", hand, CLOSING_JOINTS[0], index_touch, clock=time),
               ("tactile", "thumb"): SpringPad("thumb", hand, CLOSING_JOINTS[1], thumb_touch, clock=time),
               ("stage", ""): FakeStage(clock=time)}
    return Rig(config, devices, RigResources(config=config, clock=time, timebase=time))


def test_the_press_flexes_each_pad_on_until_it_reads_the_force() -> None:
    index_j1, thumb_j2 = CLOSING_JOINTS
    # the index pad touches 2 press steps past the start posture, the thumb already presses
    with fake_rig(POSTURES.start[index_j1] + 2 * PRESS_STEP, POSTURES.start[thumb_j2] - 0.01) as rig:
        grasp = Grasp(POSTURES, force=0.05, retract=(0.0, 0.0, -0.01))
        grasp.open(rig)
        start = grasp.run(rig)
        pads = rig.observe().tactile
        stage = rig.stage.position()
    added = start - POSTURES.start
    # 30 N/rad: one step past the touch reads 0.075 N, enough
    assert added[index_j1] == pytest.approx(3 * PRESS_STEP)
    assert added[thumb_j2] == 0.0 and np.count_nonzero(added) == 1
    assert pads["index"].forces[:, 2].sum() >= 0.05 and pads["thumb"].forces[:, 2].sum() >= 0.05
    np.testing.assert_allclose(stage, (0.0, 0.0, -0.01))  # handed over by the retreat asked for
    np.testing.assert_array_equal(grasp.start, start)


def test_the_press_gives_up_after_its_steps_and_a_force_of_none_does_not_press() -> None:
    with fake_rig(10.0, 10.0) as rig:  # the pads never touch
        start = Grasp(POSTURES, force=0.05, retract=(0.0, 0.0, -0.01)).run(rig)
        np.testing.assert_allclose((start - POSTURES.start)[list(CLOSING_JOINTS)], PRESS_STEPS * PRESS_STEP)
        assert POSTURES.grasp_force is None
        np.testing.assert_array_equal(Grasp(POSTURES, retract=(0.0, 0.0, -0.01)).run(rig), POSTURES.start)


def test_a_stage_that_cannot_let_go_needs_a_retreat() -> None:
    assert not isinstance(FakeStage(), ReleasingStage)
    with fake_rig(0.0, 0.0) as rig, pytest.raises(ConfigurationError, match="cannot let go"):
        Grasp(POSTURES).run(rig)


def test_open_moves_to_the_pregrasp_at_the_safety_layers_pace_or_times_out() -> None:
    with fake_rig(0.0, 0.0) as rig:
        with pytest.raises(DeviceTimeoutError, match="pre-grasp"):
            Grasp(POSTURES).open(rig, timeout=0.02)  # two steps of 0.05 rad: not there yet
        Grasp(POSTURES).open(rig)
        np.testing.assert_allclose(rig.hand.read().positions, POSTURES.pregrasp)


@pytest.mark.parametrize("bad", [{"force": 0.0}, {"force": float("nan")}, {"close_time": -1.0}])
def test_bad_settings_are_configuration_errors(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigurationError):
        Grasp(POSTURES, **bad)


def test_on_mujoco_the_grasp_holds_the_object_the_stage_let_go_of() -> None:
    pressing = POSTURES.pressing_to(0.05)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        assert isinstance(rig.stage, ReleasingStage)
        PinchTask(pressing).place(rig, (-0.0075, 0.0, 0.0))  # towards the index pad's base
        start = Grasp(pressing).run(rig)
        world = world_of(rig)
        assert not world.stage_holding and world.contact_location("index") is not None
        outcome = PinchTask(pressing).judge(rig, (-0.0075, 0.0, 0.0), 0, "grasp")
    assert not outcome.dropped
    assert np.all(start[list(CLOSING_JOINTS)] > POSTURES.start[list(CLOSING_JOINTS)])  # it pressed on
    np.testing.assert_array_equal(np.delete(start, CLOSING_JOINTS), np.delete(POSTURES.start, CLOSING_JOINTS))


def test_on_a_replay_the_grasp_sends_its_close_and_reads_the_recorded_pads(tmp_path: Path) -> None:
    from handsdk.control.interpolation import interpolate
    from handsdk.data import Recorder
    from handsdk.interfaces import JointTarget
    from handsdk.replay import ReplayHand, ReplayStage, replay_rig_config

    with Rig.from_config(seed_rig_config(seed=0)) as rig, Recorder(rig, tmp_path, progress=False) as rec:
        PinchTask(POSTURES).place(rig, (0.0, 0.0, 0.0))  # the object held, the hand open: no touch
        path = rec.run_episode(lambda obs: JointTarget(POSTURES.pregrasp), 200)
    grasp = Grasp(POSTURES, force=0.05, retract=(0.0, 0.0, -0.005))
    with Rig.from_config(replay_rig_config(str(path))) as rig:
        hand, stage = rig.hand, rig.stage
        assert isinstance(hand, ReplayHand) and isinstance(stage, ReplayStage)
        held_at = stage.position()
        start = grasp.run(rig)
    # the recorded pads never touch: the press runs all its steps
    np.testing.assert_allclose((start - POSTURES.start)[list(CLOSING_JOINTS)], PRESS_STEPS * PRESS_STEP)
    sent = [target.positions for _, target in hand.commands]
    assert len(sent) == 50 + 30 + PRESS_STEPS * 5 + 30  # close 0.5 s, settle, press, settle
    np.testing.assert_allclose(sent[0], interpolate(POSTURES.pregrasp, POSTURES.start, 1 / 50))
    np.testing.assert_allclose(sent[-1], start)
    moves = [position for _, kind, position in stage.commands if kind == "move_to"]
    assert len(moves) == 1  # the hand-over: the holder retreats from where it held the object
    np.testing.assert_allclose(moves[0], held_at + (0.0, 0.0, -0.005), atol=1e-4)
