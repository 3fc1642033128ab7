"""Saving and loading trained controllers: safetensors weights plus a JSON card.

A controller ``out/twist`` is two files: ``out/twist.safetensors`` (tensors only, optionally
float16 to halve the size) and ``out/twist.json`` (the :class:`ModelCard`: architecture name and
constructor arguments, input layout, normalisation statistics, a summary of the training data,
metrics, training configuration). The card is also stored in the safetensors header, so the
weights file alone is enough. Loading parses JSON and reads raw tensors; it never unpickles, so a
downloaded controller cannot run code.

>>> import tempfile, pathlib
>>> from handsdk.models.registry import build
>>> net = build("seed001-IV")
>>> stem = pathlib.Path(tempfile.mkdtemp()) / "ff"
>>> paths = save_controller(stem, net, ModelCard.for_model("seed001-IV", net))
>>> loaded, card = load_controller(stem)
>>> card.architecture, type(loaded).__name__
('seed001-IV', 'Seed001Net')
"""

from __future__ import annotations

import json
import logging
from datetime import UTC, datetime
from importlib import metadata, resources
from pathlib import Path
from typing import Any, Literal

import torch
from pydantic import BaseModel, ConfigDict, Field, ValidationError
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from handsdk.hands.allegro import INDEX, JOINT_NAMES, THUMB
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller
from handsdk.models.contract import GRID_SHAPE, INPUT_SHAPES, TACTILE_LAYOUT, part_slices
from handsdk.models.ensemble import Ensemble
from handsdk.models.normalisation import Normalisation
from handsdk.models.registry import architecture
from handsdk.stems import card_file, stem_of, weights_file

logger = logging.getLogger(__name__)

CARD_FORMAT: Literal["handsdk-controller/1"] = "handsdk-controller/1"
_META_KEY = "handsdk_card"


class InputLayout(BaseModel):
    """What the network reads and writes, so a caller can build its inputs without the code."""

    model_config = ConfigDict(extra="forbid")

    keys: list[str]
    shapes: dict[str, list[int]]
    joint_names: list[str] = Field(default_factory=lambda: [JOINT_NAMES[i] for i in INDEX + THUMB])
    wrench_order: str = "index fx fy fz tx ty tz, thumb fx fy fz tx ty tz"
    tactile_layout: str = TACTILE_LAYOUT
    grid_shape: list[int] = Field(default_factory=lambda: list(GRID_SHAPE))
    task_values: dict[str, float] = Field(default_factory=lambda: {"twist": -1.0, "push": 1.0})
    control_period_s: float = 0.01
    recurrent: bool
    output_parts: list[str]
    output_slices: dict[str, list[int]]
    # What the joint outputs mean: the next "measured" joints (the seeds), the "commanded"
    # targets, or the "correction" to posture interpolation's target at the same step (the skill
    # adds the designed motion back; see handsdk.data.datasets).
    joint_output: Literal["measured", "commanded", "correction", "goal_correction"] = "measured"


class DataSummary(BaseModel):
    """Where the training data came from and how much of it there was."""

    model_config = ConfigDict(extra="forbid")

    source: str = ""
    n_train: int = 0  # items (steps for feed-forward data, trials for sequences)
    n_val: int = 0
    n_train_steps: int = 0
    n_val_steps: int = 0
    tasks: list[str] = Field(default_factory=list)
    objects: list[str] = Field(default_factory=list)
    notes: str = ""


class Metrics(BaseModel):
    """Training outcome; losses are MSE in normalised units."""

    model_config = ConfigDict(extra="forbid")

    train_loss: float | None = None
    val_loss: float | None = None
    best_epoch: int | None = None
    epochs_run: int = 0
    optimiser_steps: int = 0
    stopped_early: bool = False
    wall_time_s: float = 0.0
    device: str = ""
    history: list[dict[str, float]] = Field(default_factory=list)
    extra: dict[str, float] = Field(default_factory=dict)


class ModelCard(BaseModel):
    """Everything needed to rebuild, feed and judge a trained controller."""

    model_config = ConfigDict(extra="forbid")

    format: Literal["handsdk-controller/1"] = CARD_FORMAT
    architecture: str
    class_name: str
    kwargs: dict[str, Any]
    inputs: InputLayout
    normalisation: Normalisation = Field(default_factory=Normalisation)
    data: DataSummary = Field(default_factory=DataSummary)
    metrics: Metrics = Field(default_factory=Metrics)
    training: dict[str, Any] = Field(default_factory=dict)
    # An output ensemble (handsdk.models.ensemble): one mixing weight per network of this
    # architecture, whose tensors are saved as members.<i>.*; empty for a single network.
    ensemble: list[float] = Field(default_factory=list)
    # Where the mix follows the task parameter: the weights at +1 (push), ``ensemble`` then
    # holding at -1 (twist); empty for one mix at every task.
    ensemble_push: list[float] = Field(default_factory=list)
    weights_dtype: Literal["float32", "float16"] = "float32"
    created_utc: str = Field(default_factory=lambda: datetime.now(UTC).isoformat(timespec="seconds"))
    versions: dict[str, str] = Field(default_factory=lambda: _versions())

    @classmethod
    def for_model(cls, name: str, model: Controller, joint_output: str = "measured", **fields: Any) -> ModelCard:
        """A card describing ``model`` (built as architecture ``name``, its joint outputs meaning
        ``joint_output``), plus any other fields."""
        keys = list(model.input_keys)
        inputs = InputLayout(
            keys=keys,
            shapes={k: list(INPUT_SHAPES[k]) for k in keys},
            recurrent=model.is_recurrent,
            output_parts=list(model.output_parts),
            output_slices={k: [s.start, s.stop] for k, s in part_slices(model.output_parts).items()},
            joint_output=joint_output,
        )
        return cls(architecture=name, class_name=type(model).__name__, kwargs=model.config(), inputs=inputs, **fields)


def _versions() -> dict[str, str]:
    try:
        handsdk_version = metadata.version("handsdk")
    except metadata.PackageNotFoundError:
        handsdk_version = "unknown"
    return {"handsdk": handsdk_version, "torch": torch.__version__}


def save_controller(
    path: str | Path, model: Controller, card: ModelCard, *, dtype: Literal["float32", "float16"] = "float32"
) -> tuple[Path, Path]:
    """Write ``<stem>.safetensors`` and ``<stem>.json``; returns both paths.

    Args:
        path: the stem (``out/twist``) or either file's name.
        model: the network; its ``state_dict()`` is saved (on the CPU, contiguous).
        card: its card; ``weights_dtype`` is set to ``dtype``.
        dtype: ``"float16"`` halves the file for shipping; loading casts back to float32.
    """
    stem = stem_of(path)
    stem.parent.mkdir(parents=True, exist_ok=True)
    card = card.model_copy(update={"weights_dtype": dtype})
    text = card.model_dump_json(indent=2)
    torch_dtype = torch.float16 if dtype == "float16" else torch.float32
    tensors = {
        k: (v.detach().to("cpu", torch_dtype) if v.is_floating_point() else v.detach().cpu()).contiguous()
        for k, v in model.state_dict().items()
    }
    weights, card_path = weights_file(stem), card_file(stem)
    save_file(tensors, str(weights), metadata={_META_KEY: text})
    card_path.write_text(text + "\n")
    logger.debug("saved %s (%s) to %s", card.architecture, dtype, weights)
    return weights, card_path


def read_card(path: str | Path) -> ModelCard:
    """The card of a saved controller: the JSON file if present, else the weights' header."""
    stem = stem_of(path)
    card_path, weights = card_file(stem), weights_file(stem)
    try:
        if card_path.exists():
            return ModelCard.model_validate_json(card_path.read_text())
        with open(weights, "rb") as f:
            header_len = int.from_bytes(f.read(8), "little")
            header = json.loads(f.read(header_len))
        return ModelCard.model_validate_json(header["__metadata__"][_META_KEY])
    except FileNotFoundError as err:
        raise ConfigurationError(f"no controller at {stem} (.json or .safetensors)") from err
    except (ValidationError, KeyError, ValueError) as err:
        raise ConfigurationError(f"controller card at {stem} is invalid: {err}") from err


def _weights_folder() -> Any:
    """``handsdk/models/weights/``: shipped controllers as ``<name>.safetensors`` + ``<name>.json``."""
    return resources.files("handsdk.models").joinpath("weights")


def shipped_controllers() -> list[str]:
    """Names of the controllers shipped inside the package (``handsdk/models/weights/``)."""
    folder = _weights_folder()
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(".safetensors")] for p in folder.iterdir() if p.name.endswith(".safetensors"))


def shipped_path(name: str) -> Path:
    """The stem of a shipped controller, for :func:`load_controller`.

    Raises:
        ConfigurationError: no controller of that name ships with this installation.
    """
    if name not in shipped_controllers():
        raise ConfigurationError(
            f"no shipped controller {name!r}; shipped: {shipped_controllers() or 'none'}"
            " (train one with `handsdk train` and load it by path)"
        )
    return Path(str(_weights_folder().joinpath(name)))


def load_controller(path: str | Path, *, device: str | torch.device = "cpu") -> tuple[Controller, ModelCard]:
    """Rebuild a saved controller from its card and weights, in eval mode.

    Raises:
        ConfigurationError: missing files, an invalid card, an unknown architecture, or weights
            that do not match the architecture.
    """
    card = read_card(path)
    arch = architecture(card.architecture)
    if arch.cls.__name__ != card.class_name:
        raise ConfigurationError(
            f"card says {card.architecture} is a {card.class_name}, but it is a {arch.cls.__name__} here"
        )
    try:
        members = [arch.cls(**card.kwargs) for _ in card.ensemble or [1.0]]
        model = Ensemble(members, card.ensemble, card.ensemble_push or None) if card.ensemble else members[0]
    except TypeError as err:
        raise ConfigurationError(f"card kwargs do not fit {card.class_name}: {err}") from err
    weights = weights_file(path)
    try:
        tensors = load_file(str(weights), device="cpu")
    except (FileNotFoundError, SafetensorError, OSError) as err:
        raise ConfigurationError(f"cannot read weights {weights}: {err}") from err
    tensors = {k: v.float() if v.is_floating_point() else v for k, v in tensors.items()}
    try:
        model.load_state_dict(tensors, strict=True)
    except RuntimeError as err:
        raise ConfigurationError(f"weights {weights} do not match {card.architecture}: {err}") from err
    return model.to(device).eval(), card
