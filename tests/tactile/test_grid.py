import numpy as np
import pytest

from handsdk.interfaces import TactileFrame
from handsdk.layouts import load_layout
from handsdk.tactile.grid import frames_to_grids, grid_mask


def _frame(layout, value):
    forces = np.full((layout.n_taxels, 3), value)
    return TactileFrame(0.0, "index", forces * 0 + 30000, forces, layout.name)


def test_seed_fingertip_grid_is_6x5x3_with_six_empty_cells():
    layout = load_layout("seed_fingertip_24")
    grids = frames_to_grids([_frame(layout, 1.0), _frame(layout, 2.0)], layout)
    assert grids.shape == (2, 3, 6, 5)
    assert int((grids[0, 0] == 0).sum()) == 6 and int(grid_mask(layout).sum()) == 24
    assert frames_to_grids([_frame(layout, 1.0)], layout, channels_last=True).shape == (1, 6, 5, 3)
    assert frames_to_grids([_frame(layout, 1.0)], layout, values="counts").max() == 30000


def test_refuses_frames_of_another_layout():
    with pytest.raises(ValueError, match="follows layout"):
        frames_to_grids([_frame(load_layout("xela_uspa44_16"), 1.0)], load_layout("seed_fingertip_24"))
