"""One vocabulary of controllers for every command: a name turned into a skill, in one place.

=================== ==============================================================================
name                the skill
=================== ==============================================================================
``interpolation``   posture interpolation control, the seeds' baseline (needs the object's postures)
``pretrained``      every network shipped in the package (``pretrained:twist_push``, ...)
``pretrained:NAME`` the shipped network ``NAME``
``pretrained-map``  the shipped correction map (:mod:`handsdk.skills.correction_map`)
``hold``            hold the posture the hand is in
``sine``            a small sinusoid on the active joints (exercises a pipeline)
``recorded``        on a replay rig: resend the recorded actions
PATH                a saved network or correction map (``out/train/seed002-III`` or either of its
                    files), or a folder of them (each ``*.safetensors`` directly inside)
``module:attr``     a :class:`~handsdk.skills.base.Skill` class (built with no arguments) or a
                    function ``obs -> JointTarget``
=================== ==============================================================================

:func:`resolve` gives one skill (``handsdk record``, ``replay``, ``demo``); :func:`resolve_all`
gives every controller a list of names stands for, each a :class:`Controller` that makes a fresh
skill per object (``handsdk eval``); :func:`policy` gives the network behind a name (the learned
demonstrator of ``handsdk collect``, the learner of ``handsdk rollouts``). An unknown name is a
:class:`~handsdk.interfaces.errors.ConfigurationError` that lists the known ones.
"""

from __future__ import annotations

import dataclasses
import importlib
import re
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import JointTarget, Observation
from handsdk.skills.base import PUSH, TASKS, TWIST, Skill
from handsdk.skills.grip_reflex import GRIP_FLOOR
from handsdk.stems import stem_of, weights_file

if TYPE_CHECKING:
    from handsdk.models.policy import ControllerPolicy
    from handsdk.skills.grip_reflex import GripReflex
    from handsdk.skills.postures import Postures

BASELINE = "interpolation"  # interpolation control's name, and its label in the tables
PRETRAINED = "pretrained"
PRETRAINED_PREFIX = "pretrained:"  # models.policy.PRETRAINED_PREFIX, spelled out: no torch import
PRETRAINED_MAP = "pretrained-map"
HOLD, SINE, RECORDED = "hold", "sine", "recorded"
KNOWN = ("interpolation, pretrained, pretrained:NAME, pretrained-map, hold, sine, recorded, a saved"
         " controller's stem or file, a folder of them, or module:attr")
# the skills that need no postures (module:attr ones neither); all others run between an object's
POSTURE_FREE = (HOLD, SINE, RECORDED)
_MODULE_ATTR = re.compile(r"[A-Za-z_][\w.]*:[A-Za-z_]\w*")

TASK_NAMES = {TWIST: "twist", PUSH: "push"}
# A task of the success and grid protocols: a task parameter on the twist-push axis, or
# "translate" (seed 001's motion, on the object's translate postures).
TaskSpec = float | str


def task_label(task: TaskSpec) -> str:
    """``-1.0`` -> ``"twist"``, ``1.0`` -> ``"push"``, ``0.5`` -> ``"+0.5"``, a name as it is."""
    return task if isinstance(task, str) else TASK_NAMES.get(task, f"{task:+.1f}")


def object_label(raw: str) -> str:
    """A card's ``"sphere 40 mm x30"`` -> ``"sphere_40"``."""
    parts = raw.split()
    return f"{parts[0]}_{parts[1]}" if len(parts) >= 3 and parts[2] == "mm" else parts[0] if parts else raw


def check_name(name: str) -> str:
    """``name`` if it is one of the vocabulary's forms (a path must exist), checked before any work
    starts; whether a shipped ``pretrained:NAME`` exists is checked on use.

    Raises:
        ConfigurationError: naming the known forms.
    """
    if name in (BASELINE, PRETRAINED, PRETRAINED_MAP, *POSTURE_FREE):
        return name
    if name.startswith(PRETRAINED_PREFIX) and len(name) > len(PRETRAINED_PREFIX):
        return name
    if Path(name).is_dir() or weights_file(name).is_file():
        return name
    if _MODULE_ATTR.fullmatch(name):
        return name
    if "/" in name or Path(name).suffix in (".safetensors", ".json"):
        raise ConfigurationError(f"no controller at {name} (no {weights_file(name)}, no folder)")
    raise ConfigurationError(f"unknown controller {name!r}; known: {KNOWN}")


def needs_postures(name: str) -> bool:
    """Whether the skill ``name`` gives runs between an object's postures."""
    return name not in POSTURE_FREE and not _is_import(name)


def _is_import(name: str) -> bool:
    return (_MODULE_ATTR.fullmatch(name) is not None and not name.startswith(PRETRAINED_PREFIX)
            and not weights_file(name).is_file())


# ------------------------------------------------------------------- skills without postures


class HoldSkill(Skill):
    """Holds the posture the hand was in at ``reset``; never done."""

    name = HOLD

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self._held = JointTarget(np.array(obs.hand.positions), timestamp=obs.time)

    def step(self, obs: Observation) -> JointTarget:
        return self._held


class SineSkill(Skill):
    """A 0.1 rad, 0.5 Hz sinusoid on ``joints`` around the posture at ``reset``; never done."""

    name = SINE

    def __init__(self, joints: Iterable[int], amplitude: float = 0.1, frequency: float = 0.5) -> None:
        super().__init__()
        self.joints = list(joints)
        self.amplitude, self.frequency = amplitude, frequency

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        self._start = np.array(obs.hand.positions)

    def step(self, obs: Observation) -> JointTarget:
        q = self._start.copy()
        q[self.joints] += self.amplitude * np.sin(2 * np.pi * self.frequency * obs.time)
        return JointTarget(q, timestamp=obs.time)


class RecordedSkill(Skill):
    """Resends the actions recorded at each step of a replayed episode (the measured joints
    where none was recorded); never done."""

    name = RECORDED

    def __init__(self, hand: Any) -> None:
        super().__init__()
        self.hand = hand

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        pass

    def step(self, obs: Observation) -> JointTarget:
        k = self.hand.timebase.step
        steps = self.hand.episode.steps
        return JointTarget(steps.action[k] if steps.has_action[k] else obs.hand.positions, timestamp=obs.time)


class FunctionSkill(Skill):
    """A function ``obs -> JointTarget`` as a skill; never done."""

    def __init__(self, function: Callable[[Observation], JointTarget], name: str) -> None:
        super().__init__()
        self.function, self.name = function, name

    def reset(self, obs: Observation, task: str | float | None = None) -> None:
        pass

    def step(self, obs: Observation) -> JointTarget:
        return self.function(obs)


def _imported(name: str) -> Skill:
    module_name, _, attr = name.partition(":")
    try:
        target = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as err:
        raise ConfigurationError(f"controller {name!r}: {err}") from err
    if isinstance(target, type) and issubclass(target, Skill):
        return target()
    if isinstance(target, Skill):
        return target
    if callable(target):
        return FunctionSkill(target, name)
    raise ConfigurationError(f"controller {name!r} is neither a Skill class nor a function obs -> JointTarget")


def _replay_hand(rig: Any) -> Any:
    from handsdk.replay import ReplayHand

    hand = None if rig is None else rig.hand
    if not isinstance(hand, ReplayHand):
        raise ConfigurationError("controller 'recorded' resends a recording: it needs a replay rig (an episode .h5)")
    return hand


# -------------------------------------------------------------------- skills between postures


@dataclass(frozen=True)
class SkillOptions:
    """:class:`~handsdk.skills.learned.LearnedSkill`'s options beyond the seeds; a controller's
    label names those that depart from the defaults (``+squeeze``, ``soft start 0 s``,
    ``no grip reflex``, ``grip reflex 0.2 N``)."""

    keep_squeeze: bool = False
    soft_start: float | None = None  # s; None: the skill's default
    # N: a grip reflex with this floor (skills.grip_reflex) under the networks that read the
    # taxels (a tactile reflex would lend the others the sense they are compared without); None: none
    grip_floor: float | None = GRIP_FLOOR

    def __post_init__(self) -> None:
        self.grip_reflex()  # a floor that is not a finite N > 0 stops here, before any episode

    def suffix(self, reads_taxels: bool = True) -> str:
        """What a controller's label gets for these options (``reads_taxels``: its network's)."""
        return (" +squeeze" if self.keep_squeeze else "") + (
            "" if self.soft_start is None else f" soft start {self.soft_start:g} s") + (
            "" if not reads_taxels or self.grip_floor == GRIP_FLOOR else
            " no grip reflex" if self.grip_floor is None else f" grip reflex {self.grip_floor:g} N")

    def grip_reflex(self, reads_taxels: bool = True) -> GripReflex | None:
        """A fresh reflex for one skill (it keeps state over a motion), or None: none set, or a
        network that does not read the taxels."""
        from handsdk.skills.grip_reflex import GripReflex

        return None if self.grip_floor is None or not reads_taxels else GripReflex(floor=self.grip_floor)


@dataclass(frozen=True)
class Controller:
    """A named controller, making a fresh skill for an object's postures.

    Attributes:
        label: its name in the tables (``interpolation``, an architecture, a file stem).
        make_skill: a fresh skill for an object's postures.
        reads_task: whether it takes any task parameter (interpolation and task-conditioned
            networks); otherwise it runs only ``trained_tasks``.
        trained_tasks: task names in its training data (empty: unknown or any).
        trained_objects: object names in its training data (empty: unknown or none).
    """

    label: str
    make_skill: Callable[[Postures], Skill]
    reads_task: bool = True
    trained_tasks: tuple[str, ...] = ()
    trained_objects: tuple[str, ...] = ()

    def runs(self, task: TaskSpec) -> bool:
        """Translate is its own motion: only controllers trained on it (or on nothing named,
        like interpolation) run it; a task-reading network runs any task parameter."""
        if not self.trained_tasks or task_label(task) in self.trained_tasks:
            return True
        return self.reads_task and task != "translate" and "translate" not in self.trained_tasks


def interpolation_controller() -> Controller:
    from handsdk.skills.interpolation import InterpolationSkill

    return Controller(BASELINE, lambda postures: InterpolationSkill(postures))


def learned_controller(path: str | Path | None = None, label: str | None = None,
                       options: SkillOptions = SkillOptions(), shipped: str | None = None) -> Controller:
    """A saved network (``path``: a stem or either file), or one shipped in the package
    (``shipped``: its name, e.g. ``"twist_push"``; labelled ``pretrained <name> (<arch>)``),
    run with ``options``.

    Raises:
        ConfigurationError: nothing loadable there, or no such shipped weights.
    """
    from handsdk.models.policy import ControllerPolicy
    from handsdk.skills.learned import LearnedSkill

    if shipped is not None:
        policy = ControllerPolicy.pretrained(shipped)
        label = label or f"pretrained {shipped} ({policy.card.architecture})"
    elif path is not None:
        policy = ControllerPolicy.from_file(path)
        label = label or stem_of(path).name
    else:
        raise ConfigurationError("learned_controller needs a path or a shipped name")
    card = policy.card
    name = label = label + options.suffix(policy.reads_taxels)
    return Controller(
        label=label,
        make_skill=lambda postures: LearnedSkill(policy, postures, name=name, keep_squeeze=options.keep_squeeze,
                                                 soft_start=options.soft_start,
                                                 grip_reflex=options.grip_reflex(policy.reads_taxels)),
        reads_task="task" in card.inputs.keys,
        trained_tasks=tuple(t.split()[0] for t in card.data.tasks),
        trained_objects=tuple(object_label(o) for o in card.data.objects),
    )


def correction_map_controller(stem: str | Path, label: str | None = None) -> Controller:
    """A correction-map clone saved by ``handsdk ceiling --save``; it runs the tasks it has
    demonstrations of.

    Raises:
        ConfigurationError: nothing loadable there.
    """
    from handsdk.skills.correction_map import CorrectionMapSkill, load_correction_maps

    maps, estimator, _ = load_correction_maps(stem)
    return Controller(
        label=label or stem_of(stem).name,
        make_skill=lambda postures: CorrectionMapSkill(postures, maps, estimator),
        reads_task=False,
        # by name where the map has one: translate's parameter 0 is not the twist-push midpoint
        trained_tasks=tuple(m.task if m.task in TASKS else task_label(t) for t, m in sorted(maps.items())),
        trained_objects=tuple(sorted({o for m in maps.values() for o in m.objects})),
    )


def saved_controller(path: str | Path, options: SkillOptions = SkillOptions()) -> Controller:
    """A saved controller of either kind: a correction map (by its card) or a network."""
    from handsdk.skills.correction_map import read_map_card

    if read_map_card(stem_of(path)) is not None:
        return correction_map_controller(path)
    return learned_controller(path, options=options)


def pretrained_controllers(options: SkillOptions = SkillOptions()) -> list[Controller]:
    """Every network shipped in the package (``twist_push``, and ``translate`` when it ships).

    Raises:
        ConfigurationError: none ships; the message says how to train one.
    """
    from handsdk.models.card import shipped_controllers
    from handsdk.skills.learned import Twist

    names = shipped_controllers()
    if not names:
        Twist.pretrained()  # raises the "how to train them" error
    return [learned_controller(shipped=n, options=options) for n in names]


def _posture_free(name: str, rig: Any) -> Controller:
    """``hold``, ``sine``, ``recorded`` or ``module:attr`` as a controller (its postures unused)."""
    if name == HOLD:
        return Controller(HOLD, lambda postures: HoldSkill())
    if name == SINE:
        if rig is None:
            raise ConfigurationError("controller 'sine' moves a rig's active joints: it needs the rig")
        joints = list(rig.hand.spec.active_joints)
        return Controller(SINE, lambda postures: SineSkill(joints))
    if name == RECORDED:
        hand = _replay_hand(rig)
        return Controller(RECORDED, lambda postures: RecordedSkill(hand))
    _imported(name)  # fails here, not on the first trial
    return Controller(name, lambda postures: _imported(name))


def resolve_all(names: Iterable[str], options: SkillOptions = SkillOptions(), rig: Any = None) -> list[Controller]:
    """Every controller ``names`` stand for (``pretrained`` and a folder stand for several), with
    labels made unique (two ``seed001-V`` stems from different folders get ``#1``, ``#2``).
    ``rig``: the rig the skills will run on, for ``sine`` and ``recorded``.

    Raises:
        ConfigurationError: an unknown name, a path with no controller, no such shipped network.
    """
    out: list[Controller] = []
    for name in names:
        check_name(name)
        if name == BASELINE:
            out.append(interpolation_controller())
        elif name == PRETRAINED:
            out.extend(pretrained_controllers(options))
        elif name.startswith(PRETRAINED_PREFIX):
            out.append(learned_controller(shipped=name.removeprefix(PRETRAINED_PREFIX), options=options))
        elif name == PRETRAINED_MAP:
            from handsdk.skills.correction_map import SHIPPED, shipped_map

            out.append(correction_map_controller(shipped_map(), label=f"pretrained {SHIPPED} correction map"))
        elif Path(name).is_dir():
            stems = sorted(stem_of(p) for p in Path(name).glob("*.safetensors"))
            if not stems:
                raise ConfigurationError(f"no *.safetensors controller in folder {name}")
            out.extend(saved_controller(s, options) for s in stems)
        elif not needs_postures(name):
            out.append(_posture_free(name, rig))
        else:
            out.append(saved_controller(name, options))
    return _numbered(out)


def resolve(name: str, postures: Postures | None = None, *, rig: Any = None,
            options: SkillOptions = SkillOptions()) -> Skill:
    """The one skill ``name`` stands for; ``postures``: the object's, for the skills that run
    between postures (:func:`needs_postures`); ``rig``: for ``sine`` and ``recorded``.

    >>> resolve("hold").name
    'hold'

    Raises:
        ConfigurationError: an unknown name, a name that stands for several controllers
            (``pretrained``, a folder), or postures missing where the skill needs them.
    """
    if needs_postures(name) and postures is None:
        check_name(name)
        raise ConfigurationError(f"controller {name!r} runs between an object's postures; none were given")
    controllers = resolve_all([name], options, rig)
    if len(controllers) != 1:
        labels = ", ".join(c.label for c in controllers)
        raise ConfigurationError(f"controller {name!r} stands for {len(controllers)} controllers ({labels});"
                                 " name one (e.g. pretrained:twist_push or a stem)")
    return controllers[0].make_skill(postures)  # type: ignore[arg-type]  # the posture-free ones ignore it


def policy(name: str) -> ControllerPolicy:
    """The network a learned controller's name stands for (``pretrained:NAME`` or a saved stem).

    Raises:
        ConfigurationError: a name from the vocabulary that is not one network, or nothing loadable.
    """
    from handsdk.models.policy import ControllerPolicy

    check_name(name)
    if name.startswith(PRETRAINED_PREFIX):
        return ControllerPolicy.pretrained(name.removeprefix(PRETRAINED_PREFIX))
    if not needs_postures(name) or name in (BASELINE, PRETRAINED, PRETRAINED_MAP) or Path(name).is_dir():
        raise ConfigurationError(f"controller {name!r} is not one network: this command needs"
                                 " pretrained:NAME or a saved network's stem")
    return ControllerPolicy.from_file(name)


def as_policy(skill: Skill, task: str | float | None = None) -> Callable[[Observation], JointTarget]:
    """``skill`` as a function ``obs -> JointTarget`` that resets it for ``task`` on the first
    observation (what :meth:`~handsdk.data.recorder.Recorder.run_episode` runs)."""
    started = False

    def step(obs: Observation) -> JointTarget:
        nonlocal started
        if not started:
            skill.reset(obs, task=task)
            started = True
        return skill.step(obs)

    return step


def _numbered(controllers: list[Controller]) -> list[Controller]:
    """Labels that repeat get ``#1``, ``#2`` in order; the others stay as they are."""
    counts = Counter(c.label for c in controllers)
    seen: Counter[str] = Counter()
    out = []
    for c in controllers:
        seen[c.label] += 1
        out.append(c if counts[c.label] == 1 else dataclasses.replace(c, label=f"{c.label} #{seen[c.label]}"))
    return out
