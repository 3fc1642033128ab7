"""Tactile layouts shipped as data: one JSON file per module type.

>>> load_layout("seed_fingertip_24").n_taxels
24
>>> sorted(available_layouts())[:2]
['seed_fingertip_24', 'twendy_one_skin_241']
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout


def available_layouts() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(__name__).iterdir() if p.name.endswith(".json"))


def layout_from_dict(data: dict[str, Any]) -> TactileLayout:
    """Build a layout from its JSON form: ``rows`` is a list of strings, ``x`` a taxel, ``.`` none;
    taxels are numbered row by row, left to right (XELA: "from top left, line by line")."""
    rows: list[str] = data["rows"]
    cells = [(r, c) for r, line in enumerate(rows) for c, ch in enumerate(line) if ch == "x"]
    width = max(len(line) for line in rows)
    return TactileLayout(
        name=data["name"],
        model=data.get("model", ""),
        grid_shape=(len(rows), width),
        cells=np.array(cells, dtype=np.int64).reshape(-1, 2),
        pitch=np.array(data["pitch_m"], dtype=float),
        surface=data["surface"],
        rest_counts=np.array(data["rest_counts"], dtype=float),
        counts_per_newton=np.array(data["counts_per_newton"], dtype=float),
        saturation_counts=(float(data["saturation_counts"][0]), float(data["saturation_counts"][1])),
        max_normal_force=float(data["max_normal_force_n"]),
        source=data.get("source", ""),
    )


@cache
def load_layout(name_or_path: str) -> TactileLayout:
    """A shipped layout by name, or a JSON file by path."""
    path = Path(name_or_path)
    if path.suffix == ".json" and path.exists():
        return layout_from_dict(json.loads(path.read_text()))
    try:
        text = resources.files(__name__).joinpath(f"{name_or_path}.json").read_text()
    except FileNotFoundError as err:
        raise ConfigurationError(
            f"unknown tactile layout {name_or_path!r}; known: {', '.join(available_layouts())}"
        ) from err
    return layout_from_dict(json.loads(text))
