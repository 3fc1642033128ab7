"""``handsdk demo``: interpolation and the shipped learned twist side by side."""

from __future__ import annotations

import json
from pathlib import Path

from handsdk.demo import demo_controllers, run_demo
from handsdk.models.card import shipped_controllers
from handsdk.skills.postures import load_postures


def test_demo_runs_every_controller_from_every_offset(tmp_path: Path) -> None:
    offsets = [(0.0, 0.0), (0.0, -0.005)]
    rows = run_demo(tmp_path, offsets=offsets)
    labels = list(demo_controllers("twist", load_postures("sphere_40")))
    assert labels[0] == "interpolation"
    assert len(rows) == len(offsets) and all(len(row) == len(labels) for row in rows)
    assert rows[0][0].success  # the centred interpolation twist
    saved = json.loads((tmp_path / "outcomes.json").read_text())
    assert list(saved) == labels and all(len(v) == len(offsets) for v in saved.values())
    table = (tmp_path / "outcomes.md").read_text()
    assert all(label in table for label in labels) and table.count("\n") == len(offsets) + 2


def test_the_shipped_learned_twist_is_in_the_demo() -> None:
    assert "twist_push" in shipped_controllers()  # handsdk/models/weights/twist_push.*
    labels = list(demo_controllers("twist", load_postures("sphere_40")))
    assert labels == ["interpolation", "learned seed002-III", "correction map"]


def test_no_learned_column_when_asked(tmp_path: Path) -> None:
    assert list(demo_controllers("push", load_postures("sphere_40"), learned=False)) == ["interpolation"]


def test_the_translate_demo_runs_on_the_translate_postures(tmp_path: Path) -> None:
    rows = run_demo(tmp_path, task="translate", offsets=[(0.0, 0.0)], learned=False)
    assert rows[0][0].success and rows[0][0].task == 0.0


def test_the_shipped_translate_runs_on_its_postures() -> None:
    from handsdk.skills.learned import Translate

    assert "translate" in shipped_controllers()  # handsdk/models/weights/translate.*
    labels = list(demo_controllers("translate", load_postures("sphere_40_translate")))
    assert labels[0] == "interpolation" and labels[1].startswith("learned seed001-")
    skill = Translate.pretrained()
    assert skill.postures.name == "sphere_40_translate" and skill.policy.predicts_goal_correction
