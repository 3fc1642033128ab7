"""Architecture names -> network classes and the seeds' presets.

A name is ``seed<NNN>-<roman numeral>`` after the paper's Table I. Each entry is a class and the
keyword arguments that make it that architecture; everything else is the class's default, which
is the paper's value. A card stores the name and the full keyword arguments, so loading needs
only this table (no pickled code).

>>> build("seed002-III").input_keys
('joints', 'tactile', 'wrench', 'task')
>>> sorted(ARCHITECTURES)[:2]
['seed001-I', 'seed001-II']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.base import Controller
from handsdk.models.seed001 import Seed001Net
from handsdk.models.seed002 import Seed002Net


@dataclass(frozen=True)
class Architecture:
    """One row of a seed's Table I: the class and the kwargs that select that row."""

    cls: type[Controller]
    preset: dict[str, Any] = field(default_factory=dict)
    summary: str = ""


ARCHITECTURES: dict[str, Architecture] = {
    "seed001-I": Architecture(Seed001Net, {}, "CNN; 3-axis taxels, F/T, joints"),
    "seed001-II": Architecture(Seed001Net, {"tactile_axes": "z"}, "CNN; z-axis taxels, F/T, joints"),
    "seed001-III": Architecture(Seed001Net, {"use_wrench": False}, "CNN; 3-axis taxels, joints"),
    "seed001-IV": Architecture(Seed001Net, {"tactile_axes": "none"}, "MLP; F/T, joints"),
    "seed001-V": Architecture(Seed001Net, {"encoder": "flat"}, "MLP; 3-axis taxels, F/T, joints"),
    "seed002-I": Architecture(Seed002Net, {"encoder": "flat"}, "LSTM; taxels, F/T, joints, task"),
    "seed002-II": Architecture(Seed002Net, {"conditioning": "none"}, "CNN-LSTM; taxels, F/T, joints"),
    "seed002-III": Architecture(Seed002Net, {}, "CNN-LSTM; taxels, F/T, joints, task"),
    "seed002-IV": Architecture(
        Seed002Net,
        {"conditioning": "pb", "use_wrench": False, "output_parts": ("joints",)},
        "CNN-LSTM with parametric bias; taxels, joints, PB",
    ),
    # Not in seed 002: architecture III with the taxel input removed and all else kept, the
    # ablation that asks what touch adds (docs/results.md), and with the F/T
    # removed as well: seed 001 counts both among the "tactile information" (its abstract), so
    # this is III without any touch.
    "seed002-III-no-taxels": Architecture(
        Seed002Net, {"encoder": "none"}, "ablation of III: LSTM on F/T, joints, task; no taxels"
    ),
    "seed002-III-no-touch": Architecture(
        Seed002Net, {"encoder": "none", "use_wrench": False},
        "ablation of III: LSTM on joints, task; no taxels, no F/T",
    ),
}

DEFAULT_ARCHITECTURE = "seed002-III"  # one network for twist and push, with the task parameter


def architecture(name: str) -> Architecture:
    try:
        return ARCHITECTURES[name]
    except KeyError as err:
        raise ConfigurationError(f"unknown architecture {name!r}; known: {', '.join(ARCHITECTURES)}") from err


def build(name: str, **overrides: Any) -> Controller:
    """A fresh network of architecture ``name``; ``overrides`` replace preset or default kwargs."""
    arch = architecture(name)
    try:
        return arch.cls(**{**arch.preset, **overrides})
    except TypeError as err:
        raise ConfigurationError(f"bad arguments for {name} ({arch.cls.__name__}): {err}") from err
