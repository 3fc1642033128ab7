"""The kept DAgger rounds (experiments/twist_push) load as controllers of the shipped architecture,
and the shipped controller is their average; translate's kept learners and experts
(experiments/translate) load as what they are."""

from pathlib import Path

import pytest
import torch

from handsdk.evaluation.protocols import resolve_controllers
from handsdk.models.averaging import average_controllers
from handsdk.models.card import load_controller, read_card, shipped_path
from handsdk.models.policy import ControllerPolicy
from handsdk.skills.correction_map import load_correction_maps

REPO = Path(__file__).resolve().parents[1]
ROUNDS = REPO / "experiments" / "twist_push"


KEPT = sorted(f.stem for f in ROUNDS.glob("round*.safetensors"))  # every kept round, new ones too


def test_the_rounds_the_docs_name_are_kept() -> None:
    assert {"round20", "round27", "round28", "round30", "round43"} <= set(KEPT)


@pytest.mark.parametrize("stem", KEPT)
def test_kept_round_loads_like_the_shipped_controller(stem: str) -> None:
    kept = ControllerPolicy.load(str(ROUNDS / stem))
    shipped = ControllerPolicy.load("pretrained:twist_push")
    assert kept.card.architecture == shipped.card.architecture
    assert kept.card.inputs == shipped.card.inputs


def test_the_shipped_twist_push_comes_back_from_the_kept_rounds() -> None:
    """Shipped = rounds 20 and 30 averaged, round 20's tactile encoder kept (docs/measurements.md,
    item 13): the recipe on its card rebuilds it tensor for tensor."""
    card = read_card(shipped_path("twist_push"))
    recipe = card.training["average"]
    assert [a["controller"] for a in recipe] == ["experiments/twist_push/round20", "experiments/twist_push/round30"]
    assert card.training["kept_from_first"] == ["encoder."]
    rebuilt, _ = average_controllers([REPO / a["controller"] for a in recipe], [a["weight"] for a in recipe],
                                     card.training["kept_from_first"])
    shipped = load_controller(shipped_path("twist_push"))[0].state_dict()
    for key, value in rebuilt.state_dict().items():  # shipped in float16, as `handsdk average` saves
        assert torch.equal(value.to(torch.float16), shipped[key].to(torch.float16)), key


TRANSLATE = REPO / "experiments" / "translate"


TRANSLATE_LEARNERS = sorted(f.stem for f in TRANSLATE.glob("learner*.safetensors"))


def test_the_translate_learners_the_readme_names_are_kept() -> None:
    assert {"learner1", "learner2", "learner2v", "learner3v", "learner4v", "learner5v", "learner6v0",
            "learner6v1", "learner7v0", "learner7v1", "learner8v", "learner9v", "learner10v", "learner11v",
            "learner12v", "learner14v"} <= set(TRANSLATE_LEARNERS)


@pytest.mark.parametrize("stem", TRANSLATE_LEARNERS)
def test_kept_translate_learners_load_as_translate_controllers(stem: str) -> None:
    [controller] = resolve_controllers([str(TRANSLATE / stem)])
    assert controller.trained_tasks == ("translate",)
    assert controller.runs("translate") and not controller.runs("twist")


@pytest.mark.parametrize("stem, objects", [("map_sphere", ("sphere_40", "sphere_50")), ("map_cyl", ("cylinder_40",)),
                                           ("map_egg", ("egg_40",)), ("map_s60", ("sphere_60",)),
                                           ("map_cyl50", ("cylinder_50",)), ("map_cyl35", ("cylinder_35",)),
                                           ("map_cube40", ("cube_40",))])
def test_kept_translate_experts_are_translate_maps(stem: str, objects: tuple[str, ...]) -> None:
    maps, _, _ = load_correction_maps(TRANSLATE / stem)
    assert list(maps) == [0.0] and maps[0.0].task == "translate" and maps[0.0].objects == objects
