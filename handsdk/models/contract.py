"""The tensor contract between datasets, networks and the policy wrapper.

A per-step sample is a mapping of float32 tensors normalised to [-1, 1] (issue 6, shared with the
datasets of issue 5):

========== ================ ==========================================================
key        shape            meaning
========== ================ ==========================================================
joints     (8,)             index j0-j3, then thumb j0-j3
wrench     (12,)            index fx fy fz tx ty tz, then thumb
tactile    (2, 3, 6, 5)     index then thumb; channels x y z on the 6x5 map, zeros where
                            no taxel sits (seed 001 Fig. 3; ``seed_fingertip_24`` layout)
task       (1,)             task parameter: twist -1, push +1 (seed 002 abstract)
next_<key> as above         the same quantity one control period (10 ms) later
========== ================ ==========================================================

Sequences carry the same keys with a leading time dimension, ``(B, T, ...)``, plus ``mask``
``(B, T)`` (1 where a step is real, 0 where it is padding). A parametric-bias network trained with
one PB per trial also needs ``trial`` (``(B,)`` int64, the trial's index in the training set).

A network predicts a flat vector made of *output parts*, in the fixed order of :data:`PARTS`:
``joints`` (8), ``wrench`` (12), ``tactile`` (144: the 24 real taxels of each fingertip, x y z
each, index first, taxels in layout order) or ``tactile_z`` (48: the normal axis only). The full
vector of seeds 001/002 is ``("joints", "wrench", "tactile")`` = 164 values. Joints always come
first, so :func:`joint_part` is a slice.

This module imports only torch, numpy and the layout loader.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.layouts import load_layout

N_JOINTS = 8
N_WRENCH = 12
N_FINGERTIPS = 2
GRID_SHAPE = (6, 5)
N_TAXELS = 24
TACTILE_LAYOUT = "seed_fingertip_24"
TACTILE_SHAPE = (N_FINGERTIPS, 3, *GRID_SHAPE)

INPUT_SHAPES: dict[str, tuple[int, ...]] = {
    "joints": (N_JOINTS,),
    "wrench": (N_WRENCH,),
    "tactile": TACTILE_SHAPE,
    "task": (1,),
}

PART_SIZES: dict[str, int] = {
    "joints": N_JOINTS,
    "wrench": N_WRENCH,
    "tactile": N_FINGERTIPS * N_TAXELS * 3,
    "tactile_z": N_FINGERTIPS * N_TAXELS,
}
PARTS = tuple(PART_SIZES)
FULL_OUTPUT = ("joints", "wrench", "tactile")


def _cells() -> npt.NDArray[np.int64]:
    layout = load_layout(TACTILE_LAYOUT)
    if layout.grid_shape != GRID_SHAPE or layout.n_taxels != N_TAXELS:
        raise ConfigurationError(f"layout {TACTILE_LAYOUT} is not a 6x5 map of 24 taxels")
    return layout.cells


TAXEL_CELLS = _cells()  # (24, 2) (row, col) of each taxel, in reading order
TAXEL_MASK = np.zeros(GRID_SHAPE, dtype=bool)
TAXEL_MASK[TAXEL_CELLS[:, 0], TAXEL_CELLS[:, 1]] = True


def check_parts(parts: Sequence[str]) -> tuple[str, ...]:
    """Validate output parts: known names, in :data:`PARTS` order, joints first, no repeats.

    Raises:
        ConfigurationError: on an unknown, repeated or misordered part, or joints missing.
    """
    parts = tuple(parts)
    unknown = [p for p in parts if p not in PART_SIZES]
    if unknown:
        raise ConfigurationError(f"unknown output parts {unknown}; known: {list(PARTS)}")
    if not parts or parts[0] != "joints":
        raise ConfigurationError(f"output parts must start with 'joints', got {list(parts)}")
    if list(parts) != sorted(set(parts), key=PARTS.index):
        raise ConfigurationError(f"output parts must be unique and in the order {list(PARTS)}")
    if "tactile" in parts and "tactile_z" in parts:
        raise ConfigurationError("choose one of 'tactile' and 'tactile_z' as output part")
    return parts


def output_size(parts: Sequence[str]) -> int:
    """Length of the output vector made of ``parts``."""
    return sum(PART_SIZES[p] for p in check_parts(parts))


def part_slices(parts: Sequence[str]) -> dict[str, slice]:
    """Where each part lies in the output vector."""
    out: dict[str, slice] = {}
    start = 0
    for part in check_parts(parts):
        out[part] = slice(start, start + PART_SIZES[part])
        start += PART_SIZES[part]
    return out


def grid_to_taxels(grid: torch.Tensor) -> torch.Tensor:
    """(..., 2, 3, 6, 5) maps -> (..., 2, 24, 3) per-taxel values, dropping the padded cells."""
    rows = torch.as_tensor(TAXEL_CELLS[:, 0], device=grid.device)
    cols = torch.as_tensor(TAXEL_CELLS[:, 1], device=grid.device)
    return grid[..., rows, cols].transpose(-1, -2)


def taxels_to_grid(taxels: npt.ArrayLike) -> npt.NDArray[np.float32]:
    """(..., 2, 24, 3) per-taxel values -> (..., 2, 3, 6, 5) maps, zeros where no taxel sits."""
    arr = np.asarray(taxels, dtype=np.float32)
    grid = np.zeros(arr.shape[:-2] + (3, *GRID_SHAPE), dtype=np.float32)
    grid[..., TAXEL_CELLS[:, 0], TAXEL_CELLS[:, 1]] = np.swapaxes(arr, -1, -2)
    return grid


def flat_tactile(grid: torch.Tensor, *, padded: bool) -> torch.Tensor:
    """Flatten the maps for a network without convolutions.

    Args:
        grid: (..., 2, 3, 6, 5).
        padded: keep the 6 empty cells per map (seed 001 architecture V: 180 values) or not
            (seed 002 architecture I: 144 values).
    """
    if padded:
        return grid.flatten(-4)
    return grid_to_taxels(grid).flatten(-3)


def build_target(batch: Mapping[str, torch.Tensor], parts: Sequence[str]) -> torch.Tensor:
    """The target vector for ``parts`` from a batch's ``next_*`` keys, shape (..., output_size)."""
    pieces = []
    for part in check_parts(parts):
        if part == "joints":
            pieces.append(batch["next_joints"])
        elif part == "wrench":
            pieces.append(batch["next_wrench"])
        elif part == "tactile":
            pieces.append(grid_to_taxels(batch["next_tactile"]).flatten(-3))
        else:
            pieces.append(grid_to_taxels(batch["next_tactile"])[..., 2].flatten(-2))
    return torch.cat(pieces, dim=-1)


def joint_part(prediction: torch.Tensor) -> torch.Tensor:
    """The predicted next joints, (..., 8), normalised like the inputs."""
    return prediction[..., :N_JOINTS]
