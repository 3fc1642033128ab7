"""Saving and loading the roll-stick dynamics ensemble: safetensors + a JSON card, no pickles.

As the controllers' (:mod:`handsdk.models.card`): ``<stem>.safetensors`` holds the tensors and
the card in its header, ``<stem>.json`` the same card. The card carries what a caller needs
besides the tensors: the inputs' layout, whether torques are read, the filtered action set the
model was trained on, the grasp threshold, the data summary and Table 1's test errors.

The shipped ensembles live in ``handsdk/models/weights/roll_stick/`` (a folder of their own:
the controller loader lists the files directly in ``weights/`` as controllers).
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from safetensors import SafetensorError, safe_open
from safetensors.torch import load_file, save_file

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.model import HIDDEN, LAYERS, MEMBERS, OUTPUTS, DynamicsEnsemble
from handsdk.stems import card_file, stem_of, weights_file

CARD_FORMAT: Literal["handsdk-roll-stick/1"] = "handsdk-roll-stick/1"
_META_KEY = "handsdk_card"
SHIPPED = ("dynamics", "dynamics_torque")  # without and with joint torques


class DynamicsCard(BaseModel):
    """What a saved roll-stick ensemble is and how it was made."""

    model_config = ConfigDict(extra="forbid")

    format: Literal["handsdk-roll-stick/1"] = CARD_FORMAT
    members: int = MEMBERS
    hidden: int = HIDDEN
    layers: int = LAYERS
    n_in: int
    torques: bool
    inputs: list[str] = Field(description="input layout, in order")
    outputs: list[str] = Field(default_factory=lambda: list(OUTPUTS))
    grasp_strength: float
    actions: list[list[float]] = Field(description="the filtered postures (index 1-3, thumb 0-3), rad")
    data: dict[str, float | int | str] = Field(default_factory=dict)
    metrics: dict[str, list[float]] = Field(default_factory=dict, description="name -> [mean, standard error]")
    training: dict[str, float | int | str] = Field(default_factory=dict)
    weights_dtype: Literal["float32", "float16"] = "float32"
    created_utc: str = Field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))

    def action_array(self) -> np.ndarray:
        return np.asarray(self.actions, dtype=float)


def input_names(torques: bool) -> list[str]:
    names = ["s", "x", "y", "sin2theta", "cos2theta"] + [f"angle_{j}" for j in ("i0", "i1", "i2", "i3", "t0", "t1", "t2", "t3")]
    if torques:
        names += [f"torque_{j}" for j in ("i0", "i1", "i2", "i3", "t0", "t1", "t2", "t3")]
    return names + [f"action_{j}" for j in ("i1", "i2", "i3", "t0", "t1", "t2", "t3")]


def save_dynamics(path: str | Path, model: DynamicsEnsemble, card: DynamicsCard,
                  dtype: Literal["float32", "float16"] = "float32") -> tuple[Path, Path]:
    """Write ``<stem>.safetensors`` and ``<stem>.json``; returns both paths."""
    stem = stem_of(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    card = card.model_copy(update={"weights_dtype": dtype})
    text = card.model_dump_json()
    cast = torch.float16 if dtype == "float16" else torch.float32
    tensors = {k: v.detach().to("cpu", cast).contiguous() for k, v in model.state_dict().items()}
    save_file(tensors, str(weights_file(stem)), metadata={_META_KEY: text})
    card_file(stem).write_text(json.dumps(json.loads(text), indent=1) + "\n")
    return weights_file(stem), card_file(stem)


def read_dynamics_card(path: str | Path) -> DynamicsCard:
    """The card: the JSON file if present, else the weights' header."""
    stem = stem_of(path)
    try:
        if card_file(stem).is_file():
            return DynamicsCard.model_validate_json(card_file(stem).read_text())
        with safe_open(str(weights_file(stem)), framework="pt") as f:
            meta = f.metadata() or {}
        if _META_KEY not in meta:
            raise ConfigurationError(f"{weights_file(stem)} carries no roll-stick card")
        return DynamicsCard.model_validate_json(meta[_META_KEY])
    except (OSError, SafetensorError, ValidationError) as error:
        raise ConfigurationError(f"cannot read the roll-stick card of {stem}: {error}") from error


def load_dynamics(path: str | Path) -> tuple[DynamicsEnsemble, DynamicsCard]:
    """The ensemble saved at ``path`` (stem or either file), in eval mode, float32."""
    card = read_dynamics_card(path)
    model = DynamicsEnsemble(card.n_in, card.torques, card.members)
    try:
        tensors = load_file(str(weights_file(stem_of(path))))
        model.load_state_dict({k: v.float() for k, v in tensors.items()})
    except (OSError, SafetensorError, RuntimeError) as error:
        raise ConfigurationError(f"cannot load roll-stick weights {path}: {error}") from error
    model.eval()
    return model, card


def shipped_dynamics_path(name: str = "dynamics") -> Path:
    """The stem of a shipped ensemble (``"dynamics"``: no torques; ``"dynamics_torque"``)."""
    folder = resources.files("handsdk.models").joinpath("weights", "roll_stick")
    stem = Path(str(folder.joinpath(name)))
    if name not in SHIPPED or not weights_file(stem).is_file():
        raise ConfigurationError(f"no shipped roll-stick model {name!r}; train one with "
                                 "scripts/train_roll_stick.py (shipped names: {', '.join(SHIPPED)})")
    return stem
