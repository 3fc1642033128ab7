from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.interfaces import HandState, Observation
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import TactileFrame, Wrench
from handsdk.models import ControllerPolicy, ModelCard, build, save_controller
from handsdk.models.card import DataSummary
from handsdk.skills.base import DoneReason
from handsdk.skills.grip_reflex import GRIP_FLOOR
from handsdk.skills.learned import ACTIVE_JOINTS, LearnedSkill, Push, Translate, Twist
from handsdk.skills.postures import load_postures

torch.set_num_threads(1)
POSTURES = load_postures("sphere_40")
PARKED = np.array([i for i in range(16) if i not in ACTIVE_JOINTS])
TINY = {"conv_channels": (2, 2), "tactile_fc": (4, 4), "hidden": (4, 4), "lstm_size": 4}


def tiny_policy(name: str = "seed002-III", seed: int = 0, **card_fields: object) -> ControllerPolicy:
    torch.manual_seed(seed)
    net = build(name, **(TINY if name.startswith("seed002") else {}))
    return ControllerPolicy(net, ModelCard.for_model(name, net, **card_fields))


def observation(t: float = 0.0, scale: float = 1.0, layout: str = "seed_fingertip_24",
                fingertips: tuple[str, ...] = ("index", "thumb")) -> Observation:
    rng = np.random.default_rng(int(t * 1000))
    hand = HandState(t, "hand", POSTURES.start + 0.01 * rng.standard_normal(16), np.zeros(16))
    tactile = {f: TactileFrame(t, f, np.zeros((24, 3)), scale * rng.random((24, 3)), layout) for f in fingertips}
    wrenches = {f: Wrench(t, f, scale * rng.standard_normal(3), 0.01 * rng.standard_normal(3)) for f in fingertips}
    return Observation(t, hand, tactile, wrenches)


def test_step_feeds_the_policy_and_parks_the_other_fingers() -> None:
    skill = Twist(tiny_policy())
    obs = observation()
    skill.reset(obs)
    target = skill.step(obs)
    assert target.positions.shape == (16,) and np.all(np.isfinite(target.positions))
    np.testing.assert_allclose(target.positions[PARKED], POSTURES.start[PARKED])
    reference = tiny_policy()
    joints, wrench, taxels = skill.inputs(obs)
    np.testing.assert_allclose(joints, obs.hand.positions[list(ACTIVE_JOINTS)])
    assert wrench.shape == (12,) and taxels.shape == (2, 24, 3)
    np.testing.assert_allclose(target.positions[list(ACTIVE_JOINTS)], reference(joints, wrench, taxels, -1.0))
    assert target.timestamp == obs.time and skill.info.steps == 1 and not skill.done


def test_reset_forgets_the_lstm_state() -> None:
    skill = Push(tiny_policy())
    first = observation(0.0)
    skill.reset(first)
    a = skill.step(first).positions
    for k in range(1, 4):
        skill.step(observation(k * 0.01, scale=3.0))
    assert skill.policy._state is not None
    skill.reset(first)
    assert skill.policy._state is None and skill.info.steps == 0
    np.testing.assert_allclose(skill.step(first).positions, a)


def test_task_parameter_reaches_the_network() -> None:
    policy = tiny_policy()
    obs = observation()
    outputs = {}
    for tau in (-1.0, 0.0, 1.0):
        skill = LearnedSkill(policy)
        skill.reset(obs, tau)
        outputs[tau] = skill.step(obs).positions
        assert skill.info.task == tau
    assert not np.allclose(outputs[-1.0], outputs[1.0])
    twist, push = Twist(policy), Push(policy)  # one network, both tasks; one skill at a time
    twist.reset(obs)
    np.testing.assert_allclose(twist.step(obs).positions, outputs[-1.0])
    push.reset(obs, "push")
    np.testing.assert_allclose(push.step(obs).positions, outputs[1.0])
    with pytest.raises(ConfigurationError, match="runs task -1.0 only"):
        twist.reset(obs, "push")
    with pytest.raises(ValueError, match="outside"):
        LearnedSkill(policy).reset(obs, 1.5)


@settings(max_examples=15, deadline=None)
@given(tau=st.floats(-1.0, 1.0), scale=st.floats(0.0, 5.0), t=st.floats(0.0, 10.0))
def test_targets_are_valid_for_any_task_and_reading(tau: float, scale: float, t: float) -> None:
    skill = LearnedSkill(tiny_policy(), task=tau)
    obs = observation(t, scale)
    skill.reset(obs)
    for _ in range(3):
        target = skill.step(obs)
        assert target.positions.shape == (16,) and np.all(np.isfinite(target.positions))
        np.testing.assert_array_equal(target.positions[PARKED], POSTURES.start[PARKED])


class _ConstantPolicy(ControllerPolicy):
    """Predicts the same joints every step, or drifts by ``speed`` rad per step."""

    def __init__(self, speed: float = 0.0) -> None:
        super().__init__(*_tiny_net_and_card())
        self.speed, self.calls = speed, 0

    def __call__(self, joints, wrench, taxel_forces, task=-1.0):  # type: ignore[no-untyped-def]
        self.calls += 1
        return np.full(8, 0.5 + self.speed * self.calls)


def _tiny_net_and_card():  # type: ignore[no-untyped-def]
    net = build("seed002-III", **TINY)
    return net, ModelCard.for_model("seed002-III", net)


@pytest.mark.parametrize("speed", [0.0, 0.01])
def test_a_completed_motion_reached_its_goal_and_says_how_far_its_targets_still_moved(speed: float) -> None:
    skill = LearnedSkill(_ConstantPolicy(speed), duration=0.2, hold=0.05)
    obs = observation()
    skill.reset(obs)
    steps = 0
    while not skill.done:
        assert skill.info.reason is DoneReason.RUNNING and skill.info.target_spread is None
        skill.step(obs)
        steps += 1
    assert steps == 25 and skill.info.reason is DoneReason.GOAL_REACHED and skill.info.progress == 1.0
    # the last 0.05 s of the motion: 6 predictions, 5 steps of ``speed`` apart
    assert skill.info.target_spread == pytest.approx(5 * speed)


def test_the_last_target_is_held_after_the_motion() -> None:
    policy = _ConstantPolicy(0.01)
    skill = LearnedSkill(policy, duration=0.2, hold=0.05)
    obs = observation()
    skill.reset(obs)
    targets = []
    while not skill.done:
        targets.append(skill.step(obs).positions)
    assert policy.calls == 20
    for held in targets[20:]:
        np.testing.assert_array_equal(held, targets[19])


def test_default_duration_is_the_postures_then_the_hold() -> None:
    skill = LearnedSkill(tiny_policy(), hold=0.3)
    assert skill.duration == pytest.approx(POSTURES.duration)
    assert skill.total_duration == pytest.approx(POSTURES.duration + 0.3)
    translate = Translate(tiny_policy("seed001-I", data=DataSummary(tasks=["translate x3"])))
    assert translate.postures.name == "sphere_40_translate" and translate.task == 0.0
    assert translate.duration == pytest.approx(load_postures("sphere_40_translate").duration)


def test_translate_runs_only_on_translate_postures() -> None:
    policy = tiny_policy("seed001-I", data=DataSummary(tasks=["translate x3"]))
    with pytest.raises(ConfigurationError, match="does not run on postures 'sphere_40'.*sphere_40_translate"):
        Translate(policy, "sphere_40")
    with pytest.raises(ConfigurationError, match="trained on \\['translate'\\] only"):
        Twist(policy)
    with pytest.raises(ConfigurationError, match="does not run on postures 'sphere_40_translate'"):
        LearnedSkill(tiny_policy(), "sphere_40_translate", task="twist")
    assert LearnedSkill(tiny_policy(), task="translate").postures.name == "sphere_40_translate"


def test_missing_sensor_or_wrong_layout_is_refused() -> None:
    skill = Twist(tiny_policy())
    with pytest.raises(ConfigurationError, match="needs tactile 'thumb', F/T 'thumb'"):
        skill.reset(observation(fingertips=("index",)))
    with pytest.raises(ConfigurationError, match="layout 'xela_uspa44'"):
        skill.reset(observation(layout="xela_uspa44"))


def test_a_network_without_task_input_runs_only_its_trained_task() -> None:
    policy = tiny_policy("seed002-II", data=DataSummary(tasks=["push"]))
    Push(policy)
    with pytest.raises(ConfigurationError, match="trained on \\['push'\\] only"):
        Twist(policy)


def test_checkpoint_and_pretrained(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from handsdk.models import card as card_module

    policy = tiny_policy()
    save_controller(tmp_path / "twist_push", policy.model, policy.card)
    skill = Twist.from_checkpoint(tmp_path / "twist_push.safetensors")
    assert isinstance(skill, Twist) and skill.architecture == "seed002-III"
    monkeypatch.setattr(card_module, "_weights_folder", lambda: tmp_path / "none")
    with pytest.raises(ConfigurationError, match="no shipped weights for Push.*handsdk train"):
        Push.pretrained()
    with pytest.raises(ConfigurationError, match="no shipped weights for Translate"):
        Translate.pretrained()
    monkeypatch.setattr(card_module, "_weights_folder", lambda: tmp_path)
    obs = observation()
    for cls in (Twist, Push):
        loaded = cls.pretrained()
        loaded.reset(obs)
        assert loaded.step(obs).positions.shape == (16,)
        # the grip reflex runs under it as handsdk eval runs it, unless asked not to
        assert loaded.grip_reflex is not None and loaded.grip_reflex.floor == GRIP_FLOOR
        assert cls.pretrained(grip_reflex=None).grip_reflex is None


def test_keep_squeeze_adds_the_start_grasps_offset() -> None:
    obs = observation()
    offset = POSTURES.start[list(ACTIVE_JOINTS)] - obs.hand.positions[list(ACTIVE_JOINTS)]
    plain, squeezing = LearnedSkill(_ConstantPolicy()), LearnedSkill(_ConstantPolicy(), keep_squeeze=True)
    for skill in (plain, squeezing):
        skill.reset(obs)
    np.testing.assert_allclose(plain.step(obs).positions[list(ACTIVE_JOINTS)], 0.5)
    np.testing.assert_allclose(squeezing.step(obs).positions[list(ACTIVE_JOINTS)], 0.5 + offset)


def test_a_grip_reflex_squeezes_under_the_networks_targets() -> None:
    from handsdk.hands.allegro import CLOSING_JOINTS
    from handsdk.skills.grip_reflex import GripReflex

    obs = observation(scale=0.001)  # pads all but untouched: 24 taxels of at most 1 mN
    plain, reflexed = LearnedSkill(_ConstantPolicy()), LearnedSkill(_ConstantPolicy(), grip_reflex=GripReflex(rate=0.01))
    for skill in (plain, reflexed):
        skill.reset(obs)
    for step in range(1, 4):
        gap = reflexed.step(obs).positions - plain.step(obs).positions
        np.testing.assert_allclose(gap[list(CLOSING_JOINTS)], 0.01 * step)
        assert np.count_nonzero(gap) == 2
    reflexed.reset(obs)  # a new motion starts without the squeeze: one step's worth again
    gap = reflexed.step(obs).positions - plain.step(obs).positions
    np.testing.assert_allclose(gap[list(CLOSING_JOINTS)], 0.01)


def correction_policy(bound: float = 0.1, joint_output: str = "correction", centre: float = 0.0,
                      **norm: tuple[np.ndarray, np.ndarray]) -> ControllerPolicy:
    """A seed002-III whose every weight is zero: it predicts the middle of its output range,
    ``centre`` (a zero correction by default)."""
    from handsdk.models.normalisation import Normalisation

    net = build("seed002-III", **TINY)
    with torch.no_grad():
        for p in net.parameters():
            p.zero_()
    ranges = norm or {joint_output: ((centre - bound) * np.ones(8), (centre + bound) * np.ones(8))}
    card = ModelCard.for_model("seed002-III", net, joint_output=joint_output,
                               normalisation=Normalisation.from_arrays(**ranges))
    return ControllerPolicy(net, card)


def test_a_correction_controller_adds_posture_interpolation_back() -> None:
    from handsdk.skills.interpolation import InterpolationSkill

    policy = correction_policy()
    assert policy.predicts_correction
    learned, interpolation = Push(policy, POSTURES), InterpolationSkill(POSTURES)
    obs = observation()
    learned.reset(obs)
    interpolation.reset(obs, "push")
    for k in range(int(POSTURES.duration / 0.01)):
        a, b = learned.step(observation(0.01 * k)), interpolation.step(observation(0.01 * k))
        np.testing.assert_allclose(a.positions[list(ACTIVE_JOINTS)], b.positions[list(ACTIVE_JOINTS)], atol=1e-12)
    np.testing.assert_allclose(a.positions[list(ACTIVE_JOINTS)], POSTURES.goal(1.0)[list(ACTIVE_JOINTS)])


def test_a_goal_correction_acts_in_proportion_to_the_motions_progress() -> None:
    from handsdk.skills.interpolation import InterpolationSkill

    policy = correction_policy(joint_output="goal_correction", centre=0.05)
    assert policy.predicts_correction and policy.predicts_goal_correction
    learned, interpolation = Push(policy, POSTURES), InterpolationSkill(POSTURES)
    obs = observation()
    learned.reset(obs)
    interpolation.reset(obs, "push")
    active = list(ACTIVE_JOINTS)
    for k in range(int(POSTURES.duration / 0.01)):
        a, b = learned.step(observation(0.01 * k)), interpolation.step(observation(0.01 * k))
        progress = (k + 1) * 0.01 / POSTURES.duration
        np.testing.assert_allclose(a.positions[active], b.positions[active] + 0.05 * progress, atol=1e-9)
    np.testing.assert_allclose(a.positions[active], POSTURES.goal(1.0)[active] + 0.05, atol=1e-9)


@pytest.mark.parametrize("soft_start", [None, 0.0, 0.2])
def test_a_soft_start_fades_a_correction_in_from_the_designed_motion(soft_start: float | None) -> None:
    from handsdk.skills.interpolation import InterpolationSkill
    from handsdk.skills.learned import SOFT_START

    learned = Push(correction_policy(centre=0.05), POSTURES, soft_start=soft_start)
    fade = SOFT_START if soft_start is None else soft_start  # correction targets: on by default
    assert learned.soft_start == fade
    interpolation = InterpolationSkill(POSTURES)
    learned.reset(observation())
    interpolation.reset(observation(), "push")
    active = list(ACTIVE_JOINTS)
    for k in range(int(POSTURES.duration / 0.01)):
        a, b = learned.step(observation(0.01 * k)), interpolation.step(observation(0.01 * k))
        weight = min(1.0, (k + 1) * 0.01 / fade) if fade else 1.0
        np.testing.assert_allclose(a.positions[active], b.positions[active] + 0.05 * weight, atol=1e-9)


def test_a_soft_start_is_off_by_default_for_goal_corrections_and_joints() -> None:
    assert Push(correction_policy(joint_output="goal_correction"), POSTURES).soft_start == 0.0
    assert LearnedSkill(_ConstantPolicy()).soft_start == 0.0
    with pytest.raises(ConfigurationError, match="soft_start"):
        LearnedSkill(_ConstantPolicy(), soft_start=-0.1)
    with pytest.raises(ConfigurationError, match="soft_start"):
        LearnedSkill(_ConstantPolicy(), soft_start=float("nan"))


def test_a_correction_card_without_its_statistics_is_refused() -> None:
    with pytest.raises(ConfigurationError, match="correction"):
        correction_policy(joints=(np.zeros(8), np.ones(8)))


def test_a_correction_controller_settles_on_its_correction() -> None:
    skill = Twist(correction_policy(), POSTURES)
    skill.reset(observation())
    while not skill.done:
        skill.step(observation())
    # the designed motion moves to its last step, the (zero) correction never does
    assert skill.info.reason is DoneReason.GOAL_REACHED


def test_the_shipped_twist_that_succeeds_says_it_reached_its_goal() -> None:
    from handsdk.config import seed_rig_config
    from handsdk.rig import Rig
    from handsdk.sim.tasks import run_episode
    from handsdk.skills.grasp import GRASP_FORCE

    postures = POSTURES.pressing_to(GRASP_FORCE)
    skill = Twist.pretrained(postures)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        outcome = run_episode(rig, skill, postures, "twist")
    assert outcome.success
    assert skill.info.reason is DoneReason.GOAL_REACHED and skill.info.target_spread is not None
