"""Saving and loading seed 004's models: safetensors arrays plus a JSON card, never pickles.

One format serves the forward model (network weights and normalisation), the threshold evaluator
(three thresholds) and the SVM (support vectors, dual coefficients, intercept, gamma, the chosen
features and their scaling): ``<stem>.safetensors`` holds the arrays with the card in its header,
``<stem>.json`` the same card. The shipped ones live in ``handsdk/models/weights/pull/``.
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from safetensors import SafetensorError, safe_open
from safetensors.numpy import save_file

from handsdk.interfaces.errors import ConfigurationError
from handsdk.stems import card_file, stem_of, weights_file

CARD_FORMAT: Literal["handsdk-pull/1"] = "handsdk-pull/1"
_META_KEY = "handsdk_card"
Kind = Literal["forward_model", "thresholds", "svm"]


class PullCard(BaseModel):
    """What a saved seed-004 model is, its settings, its data and its measured quality."""

    model_config = ConfigDict(extra="forbid")

    format: Literal["handsdk-pull/1"] = CARD_FORMAT
    kind: Kind
    task: str
    settings: dict[str, Any] = Field(default_factory=dict, description="constructor arguments, feature names")
    data: dict[str, Any] = Field(default_factory=dict)
    metrics: dict[str, Any] = Field(default_factory=dict)
    created_utc: str = Field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))


def save_arrays(path: str | Path, arrays: dict[str, np.ndarray], card: PullCard) -> tuple[Path, Path]:
    """Write ``<stem>.safetensors`` (float32 arrays, float64 kept where given) and ``<stem>.json``."""
    stem = stem_of(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    text = card.model_dump_json()
    save_file({k: np.ascontiguousarray(v) for k, v in arrays.items()}, str(weights_file(stem)),
              metadata={_META_KEY: text})
    card_file(stem).write_text(json.dumps(json.loads(text), indent=1) + "\n")
    return weights_file(stem), card_file(stem)


def load_arrays(path: str | Path, kind: Kind) -> tuple[dict[str, np.ndarray], PullCard]:
    """The arrays and card of ``<stem>.safetensors``.

    Raises:
        ConfigurationError: missing or unreadable file, a card of another format or kind.
    """
    file = weights_file(stem_of(path))
    if not file.is_file():
        raise ConfigurationError(f"no seed-004 model at {file}")
    try:
        with safe_open(str(file), framework="numpy") as handle:
            meta = handle.metadata() or {}
            arrays = {k: handle.get_tensor(k) for k in handle.keys()}  # noqa: SIM118 (safe_open has no iteration)
        card = PullCard.model_validate_json(meta.get(_META_KEY, "{}"))
    except (SafetensorError, ValidationError, OSError) as err:
        raise ConfigurationError(f"{file} is not a seed-004 model: {err}") from err
    if card.kind != kind:
        raise ConfigurationError(f"{file} holds a {card.kind}, not a {kind}")
    return arrays, card


def shipped(name: str) -> Path:
    """The stem of a model shipped in the package (``roll_forward``, ``pull_svm``, ...)."""
    stem = Path(str(resources.files("handsdk.models").joinpath("weights", "pull", name)))
    if not weights_file(stem).is_file():
        raise ConfigurationError(f"no shipped seed-004 model {name!r} (expected {weights_file(stem)})")
    return stem
