"""One controller vocabulary: every command that runs a controller takes the same names with
``--controller``, and ``handsdk.controllers`` resolves them in one place."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsdk import controllers
from handsdk.cli import build_parser, main
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.skills.base import Skill
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

# the options each command needs besides --controller
REQUIRED = {
    "demo": [],
    "record": ["--out", "x"],
    "replay": ["episode.h5"],
    "eval": [],
    "collect": ["--out", "x", "--demonstrator", "learned"],
    "rollouts": ["--out", "x"],
}
NAMES = ["interpolation", "pretrained", "pretrained:twist_push", "pretrained-map", "hold", "sine", "recorded",
         "out/train/seed002-III", "out/train", "mypkg.skills:TwistSkill"]
POSTURES = load_postures("sphere_40")


@pytest.mark.parametrize("command", sorted(REQUIRED))
@pytest.mark.parametrize("name", NAMES)
def test_every_command_that_runs_a_controller_takes_the_same_names(command: str, name: str) -> None:
    parsed = build_parser().parse_args([command, *REQUIRED[command], "--controller", name]).controller
    assert parsed in (name, [name])


@pytest.mark.parametrize("command", sorted(REQUIRED))
def test_an_unknown_name_is_one_line_listing_the_known_ones(command: str, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = str(tmp_path / "out")
    argv = [out if a == "x" else str(tmp_path / a) if a.endswith(".h5") else a for a in REQUIRED[command]]
    if command in ("demo", "eval"):
        argv += ["--out", out]
    assert main([command, *argv, "--controller", "nonsense"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert f"handsdk {command}: unknown controller 'nonsense'; known: interpolation, pretrained," in err
    assert not list(tmp_path.glob("out/**/*.h5"))


def test_collect_and_rollouts_keep_learner_as_an_alias() -> None:
    parser = build_parser()
    assert parser.parse_args(["rollouts", "--out", "x", "--learner", "pretrained:twist_push"]).controller == \
        "pretrained:twist_push"
    assert parser.parse_args(["collect", "--out", "x", "--learner", "a/stem"]).controller == "a/stem"


def test_record_runs_a_shipped_network(tmp_path: Path) -> None:
    assert main(["record", "--rig", "seed", "--controller", "pretrained:twist_push", "--object", "sphere_40",
                 "--task", "twist", "--steps", "12", "--out", str(tmp_path), "--quiet"]) == 0
    from handsdk.data import Episode

    episode = Episode.open(tmp_path / "episode_000000.h5")
    assert episode.attrs["controller"] == "pretrained:twist_push" and len(episode.steps) == 12


def test_resolve_gives_the_skill_a_name_stands_for() -> None:
    assert isinstance(controllers.resolve("interpolation", POSTURES), InterpolationSkill)
    learned = controllers.resolve("pretrained:twist_push", POSTURES)
    assert type(learned).__name__ == "LearnedSkill" and "twist_push" in learned.name
    assert isinstance(controllers.resolve("hold"), controllers.HoldSkill)
    assert type(controllers.resolve("pretrained-map", POSTURES)).__name__ == "CorrectionMapSkill"


def test_resolve_refuses_names_it_cannot_make_one_skill_of(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match="known: interpolation, pretrained, pretrained:NAME"):
        controllers.resolve("nonsense")
    with pytest.raises(ConfigurationError, match="runs between an object's postures"):
        controllers.resolve("interpolation")
    with pytest.raises(ConfigurationError, match="stands for 2 controllers"):
        controllers.resolve("pretrained", POSTURES)
    with pytest.raises(ConfigurationError, match="needs a replay rig"):
        controllers.resolve("recorded")
    with pytest.raises(ConfigurationError, match="needs the rig"):
        controllers.resolve("sine")
    with pytest.raises(ConfigurationError, match="no controller at"):
        controllers.resolve(str(tmp_path / "missing"), POSTURES)
    with pytest.raises(ConfigurationError, match="No module named"):
        controllers.resolve("no_such_module:Skill")
    with pytest.raises(ConfigurationError, match="no shipped|no controller named|roll"):
        controllers.resolve("pretrained:roll", POSTURES)


def test_policy_is_one_network() -> None:
    assert controllers.policy("pretrained:twist_push").card.architecture == "seed002-III"
    for name in ("interpolation", "pretrained", "hold", "pretrained-map"):
        with pytest.raises(ConfigurationError, match="not one network"):
            controllers.policy(name)


class Still(Skill):
    """A Skill class named as module:attr."""

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self.q = np.array(obs.hand.positions)

    def step(self, obs: Observation) -> JointTarget:
        return JointTarget(self.q, timestamp=obs.time)


def hold_still(obs: Observation) -> JointTarget:
    return JointTarget(np.array(obs.hand.positions), timestamp=obs.time)


def test_module_attr_names_a_skill_class_or_a_function(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "vocabulary_plugin", sys.modules[__name__])
    assert isinstance(controllers.resolve("vocabulary_plugin:Still"), Still)
    wrapped = controllers.resolve("vocabulary_plugin:hold_still")
    assert isinstance(wrapped, controllers.FunctionSkill) and wrapped.function is hold_still
    assert not controllers.needs_postures("vocabulary_plugin:Still")
    [labelled] = controllers.resolve_all(["vocabulary_plugin:Still"])
    assert labelled.label == "vocabulary_plugin:Still"


def test_repeated_labels_are_numbered(tmp_path: Path) -> None:
    labels = [c.label for c in controllers.resolve_all(["interpolation", "hold", "hold"])]
    assert labels == ["interpolation", "hold #1", "hold #2"]


def test_the_demo_runs_named_controllers(tmp_path: Path) -> None:
    from handsdk.demo import run_demo

    [row] = run_demo(tmp_path, offsets=[(0.0, 0.0)], controllers=["interpolation", "hold"])
    assert [o.controller for o in row] == ["interpolation", "hold"]
    assert row[0].success and not row[1].success  # holding the start posture twists nothing
