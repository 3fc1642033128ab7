"""The tensor contract: taxel maps, output parts, targets."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.interfaces.errors import ConfigurationError
from handsdk.layouts import load_layout
from handsdk.models.contract import (
    FULL_OUTPUT,
    TAXEL_MASK,
    build_target,
    check_parts,
    flat_tactile,
    grid_to_taxels,
    joint_part,
    output_size,
    part_slices,
    taxels_to_grid,
)

torch.set_num_threads(1)
finite = st.floats(-10, 10, allow_nan=False, width=32)


@settings(max_examples=25, deadline=None)
@given(arrays(np.float32, (2, 24, 3), elements=finite))
def test_taxels_round_trip_through_the_map(taxels: np.ndarray) -> None:
    grid = taxels_to_grid(taxels)
    assert grid.shape == (2, 3, 6, 5)
    assert np.all(grid[..., ~TAXEL_MASK] == 0.0)  # zeros where no taxel sits (seed 001 Fig. 3)
    np.testing.assert_array_equal(grid_to_taxels(torch.from_numpy(grid)).numpy(), taxels)


def test_map_matches_the_layout_module() -> None:
    layout = load_layout("seed_fingertip_24")
    taxels = np.random.default_rng(0).normal(size=(2, 24, 3))
    np.testing.assert_allclose(taxels_to_grid(taxels), layout.to_grid(taxels), rtol=1e-6)
    assert TAXEL_MASK.sum() == 24


def test_output_sizes_follow_the_papers() -> None:
    assert output_size(FULL_OUTPUT) == 164  # 8 + 12 + 144 (seed 001 Sec. III-A)
    assert output_size(("joints", "wrench", "tactile_z")) == 68
    assert output_size(("joints", "tactile")) == 152
    assert output_size(("joints",)) == 8
    assert part_slices(FULL_OUTPUT)["tactile"] == slice(20, 164)


@pytest.mark.parametrize("parts", [(), ("wrench", "joints"), ("joints", "joints"), ("joints", "skin"),
                                   ("joints", "tactile", "tactile_z")])
def test_bad_parts_are_refused(parts: tuple[str, ...]) -> None:
    with pytest.raises(ConfigurationError):
        check_parts(parts)


def test_targets_and_joint_part() -> None:
    g = torch.Generator().manual_seed(0)
    batch = {"next_joints": torch.randn(4, 8, generator=g), "next_wrench": torch.randn(4, 12, generator=g),
             "next_tactile": torch.randn(4, 2, 3, 6, 5, generator=g)}
    target = build_target(batch, FULL_OUTPUT)
    assert target.shape == (4, 164)
    torch.testing.assert_close(joint_part(target), batch["next_joints"])
    z = build_target(batch, ("joints", "tactile_z"))[:, 8:]
    torch.testing.assert_close(z, grid_to_taxels(batch["next_tactile"])[..., 2].flatten(-2))
    assert flat_tactile(batch["next_tactile"], padded=True).shape == (4, 180)
    assert flat_tactile(batch["next_tactile"], padded=False).shape == (4, 144)
