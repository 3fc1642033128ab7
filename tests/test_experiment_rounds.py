"""The kept DAgger rounds (experiments/twist_push) load as controllers of the shipped architecture."""

from pathlib import Path

import pytest

from handsdk.models.policy import ControllerPolicy

ROUNDS = Path(__file__).resolve().parents[1] / "experiments" / "twist_push"


KEPT = sorted(f.stem for f in ROUNDS.glob("round*.safetensors"))  # every kept round, new ones too


def test_the_rounds_the_docs_name_are_kept() -> None:
    assert {"round27", "round28", "round30"} <= set(KEPT)


@pytest.mark.parametrize("stem", KEPT)
def test_kept_round_loads_like_the_shipped_controller(stem: str) -> None:
    kept = ControllerPolicy.load(str(ROUNDS / stem))
    shipped = ControllerPolicy.load("pretrained:twist_push")
    assert kept.card.architecture == shipped.card.architecture
    assert kept.card.inputs == shipped.card.inputs
