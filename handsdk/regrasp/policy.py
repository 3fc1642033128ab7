"""A trained regrasp network as one object: the scalings, the optional feature extractor (the
stacked autoencoder or PCA), and the feedforward controller; saved as safetensors + a JSON card
(never a pickle)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
import torch
from safetensors.torch import load_file, save_file

from handsdk.interfaces.errors import ConfigurationError
from handsdk.regrasp.dataset import Scaling
from handsdk.regrasp.features import N_SENSORS, PROPRIOCEPTION
from handsdk.regrasp.networks import FeedforwardController, StackedAutoencoder
from handsdk.regrasp.pca import Pca

CARD_FORMAT = "handsdk-regrasp/1"
Features = Literal["raw", "sae", "pca"]


@dataclass(frozen=True)
class InputSpec:
    """What the controller is given (seed 000 Sec. V, VI).

    features: the raw 93 values, or the autoencoder's / PCA's ``n_features`` features of them;
    tactile: False keeps only the motor angles and spring displacements (Sec. V-B; raw only);
    size, shape: append the size and the shape code (Sec. IV-A).
    """

    features: Features = "raw"
    n_features: int = N_SENSORS
    tactile: bool = True
    size: bool = True
    shape: bool = False

    def __post_init__(self) -> None:
        if self.features != "raw" and not self.tactile:
            raise ConfigurationError("the autoencoder and PCA take the full sensor vector (tactile=True)")

    @property
    def label(self) -> str:
        base = {"raw": "raw" if self.tactile else "no-tactile", "sae": f"SAE{self.n_features}",
                "pca": f"PCA{self.n_features}"}[self.features]
        return base + ("+size" if self.size else "") + ("+shape" if self.shape else "")


@dataclass
class RegraspPolicy:
    inputs: InputSpec
    sensor_scaling: Scaling
    target_scaling: Scaling
    controller: FeedforwardController
    encoder: StackedAutoencoder | Pca | None = None
    card: dict[str, Any] = field(default_factory=dict)

    def features(self, scaled_sensors: np.ndarray, size: npt.ArrayLike, shape: npt.ArrayLike) -> np.ndarray:
        """(N, n_in) controller inputs from normalised sensor vectors (N, 93) and codes (N,)."""
        x = np.asarray(scaled_sensors, dtype=float)
        if isinstance(self.encoder, Pca):
            f = self.encoder.transform(x)
        elif isinstance(self.encoder, StackedAutoencoder):
            with torch.no_grad():
                f = self.encoder.encode(torch.as_tensor(x, dtype=torch.float32)).double().numpy()
        else:
            f = x if self.inputs.tactile else x[:, PROPRIOCEPTION]
        extra = [np.asarray(size, dtype=float).reshape(-1, 1)] if self.inputs.size else []
        extra += [np.asarray(shape, dtype=float).reshape(-1, 1)] if self.inputs.shape else []
        return np.concatenate([f, *extra], axis=1)

    def next_targets(self, sensors: npt.ArrayLike, size: float, shape: float = 0.0) -> np.ndarray:
        """(7,) rad: the next motor angles of the controlled motors, from one raw sensor vector (93,)."""
        x = self.sensor_scaling.apply(np.asarray(sensors, dtype=float).reshape(1, -1))
        inputs = self.features(np.clip(x, -1.5, 1.5), [size], [shape])
        with torch.no_grad():
            y = self.controller(torch.as_tensor(inputs, dtype=torch.float32)).double().numpy()[0]
        return self.target_scaling.invert(y)

    # -- files ------------------------------------------------------------------------------
    def save(self, stem: str | Path) -> tuple[Path, Path]:
        """``stem.safetensors`` and ``stem.json``."""
        stem = Path(stem)
        tensors = {f"controller.{k}": v.detach().contiguous() for k, v in self.controller.state_dict().items()}
        for name, s in (("sensor", self.sensor_scaling), ("target", self.target_scaling)):
            tensors[f"{name}_low"] = torch.as_tensor(s.low, dtype=torch.float64)
            tensors[f"{name}_high"] = torch.as_tensor(s.high, dtype=torch.float64)
        if isinstance(self.encoder, Pca):
            tensors["pca.mean"] = torch.as_tensor(self.encoder.mean)
            tensors["pca.components"] = torch.as_tensor(np.ascontiguousarray(self.encoder.components))
        elif isinstance(self.encoder, StackedAutoencoder):
            tensors.update({f"sae.{k}": v.detach().contiguous() for k, v in self.encoder.state_dict().items()})
        stem.parent.mkdir(parents=True, exist_ok=True)
        weights, card = stem.with_suffix(".safetensors"), stem.with_suffix(".json")
        save_file(tensors, str(weights))
        card.write_text(json.dumps({"format": CARD_FORMAT, "inputs": asdict(self.inputs), **self.card}, indent=1))
        return weights, card

    @classmethod
    def load(cls, stem: str | Path) -> RegraspPolicy:
        """Raises ConfigurationError: missing files, another format, or tensors that do not fit the card."""
        stem = Path(stem)
        weights, card_path = stem.with_suffix(".safetensors"), stem.with_suffix(".json")
        if not weights.is_file() or not card_path.is_file():
            raise ConfigurationError(f"a regrasp policy needs {weights} and {card_path}")
        card = json.loads(card_path.read_text())
        if card.get("format") != CARD_FORMAT:
            raise ConfigurationError(f"{card_path} is not a {CARD_FORMAT} card (format {card.get('format')!r})")
        inputs = InputSpec(**card["inputs"])
        t = load_file(str(weights))
        try:
            scalings = [Scaling(t[f"{n}_low"].numpy(), t[f"{n}_high"].numpy()) for n in ("sensor", "target")]
            ctrl = {k.removeprefix("controller."): v for k, v in t.items() if k.startswith("controller.")}
            controller = FeedforwardController(ctrl["hidden.weight"].shape[1], ctrl["out.weight"].shape[0])
            controller.load_state_dict(ctrl)
            encoder: StackedAutoencoder | Pca | None = None
            if inputs.features == "pca":
                encoder = Pca(t["pca.mean"].numpy(), t["pca.components"].numpy())
            elif inputs.features == "sae":
                sae = StackedAutoencoder(N_SENSORS, inputs.n_features)
                sae.load_state_dict({k.removeprefix("sae."): v for k, v in t.items() if k.startswith("sae.")})
                encoder = sae
        except (KeyError, RuntimeError) as err:
            raise ConfigurationError(f"{weights} does not match its card {card_path}: {err}") from err
        rest = {k: v for k, v in card.items() if k not in ("format", "inputs")}
        return cls(inputs, scalings[0], scalings[1], controller.eval(), encoder, rest)
