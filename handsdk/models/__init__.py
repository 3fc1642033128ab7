"""The seeds' learned controllers as torch modules, with their cards and a policy wrapper.

- :mod:`handsdk.models.contract`: the tensor layout shared with the datasets.
- :mod:`handsdk.models.seed001`: architectures I-V of seed 001 (feed-forward).
- :mod:`handsdk.models.seed002`: architectures I-IV of seed 002 (LSTM, CNN-LSTM, PB).
- :mod:`handsdk.models.registry`: names (``"seed002-III"``) -> classes and presets.
- :mod:`handsdk.models.card`: safetensors weights + JSON card, loaded without unpickling.
- :mod:`handsdk.models.policy`: one observation in physical units -> next joint targets.

Skills import from here; nothing here imports skills, sims, drivers or replay.
"""

from handsdk.extras import missing_extra

try:
    import torch  # noqa: F401  (every module here needs it: say which extra installs it)
except ModuleNotFoundError as err:
    raise missing_extra("torch", "the learned controllers") from err

from handsdk.models.card import ModelCard, load_controller, read_card, save_controller
from handsdk.models.normalisation import Normalisation
from handsdk.models.policy import ControllerPolicy
from handsdk.models.registry import ARCHITECTURES, DEFAULT_ARCHITECTURE, build

__all__ = [
    "ARCHITECTURES",
    "DEFAULT_ARCHITECTURE",
    "ControllerPolicy",
    "ModelCard",
    "Normalisation",
    "build",
    "load_controller",
    "read_card",
    "save_controller",
]
