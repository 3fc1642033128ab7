"""Skills behind one API (:class:`~handsdk.skills.base.Skill`: ``reset(obs, task)``,
``step(obs) -> JointTarget``, ``done``, ``info``), and the grasp that starts them.

>>> from handsdk.skills import Grasp, InterpolationSkill, Push, Translate, Twist
>>> Twist.task_name, Push.task_name, Translate.task_name
('twist', 'push', 'translate')

The learned skills (:mod:`handsdk.skills.learned`) need torch; they load on first use, so that
``from handsdk.skills import Grasp`` runs where torch is not installed.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from handsdk.skills.base import DoneReason, Skill, SkillInfo
from handsdk.skills.grasp import Grasp
from handsdk.skills.grip_reflex import GripReflex
from handsdk.skills.interpolation import InterpolationSkill

if TYPE_CHECKING:
    from handsdk.skills.correction_map import CorrectionMapSkill
    from handsdk.skills.learned import LearnedSkill, Push, Translate, Twist

_LAZY = {"Twist": "learned", "Push": "learned", "Translate": "learned", "LearnedSkill": "learned",
         "CorrectionMapSkill": "correction_map"}

__all__ = ["CorrectionMapSkill", "DoneReason", "Grasp", "GripReflex", "InterpolationSkill", "LearnedSkill", "Push",
           "Skill", "SkillInfo", "Translate", "Twist"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f"handsdk.skills.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
