import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.interfaces import ConfigurationError
from handsdk.layouts import available_layouts, load_layout


def test_seed_layout_is_24_taxels_on_a_6x5_map_with_6_empty_cells():
    layout = load_layout("seed_fingertip_24")
    assert layout.n_taxels == 24
    assert layout.grid_shape == (6, 5)
    assert (~layout.mask).sum() == 6


@pytest.mark.parametrize("name, n, model", [("xela_uscuah_30", 30, "uSCuAH"),
                                            ("xela_uspa44_16", 16, "uSPa44"),
                                            ("xela_uspa46_24", 24, "uSPa46")])
def test_xela_layouts(name, n, model):
    layout = load_layout(name)
    assert layout.n_taxels == n and layout.model == model


def test_unknown_layout_lists_the_known_ones():
    with pytest.raises(ConfigurationError, match="seed_fingertip_24"):
        load_layout("nope")


@settings(max_examples=50, deadline=None)
@given(st.sampled_from(available_layouts()), st.data())
def test_grid_round_trip(name, data):
    layout = load_layout(name)
    values = data.draw(arrays(np.float64, (layout.n_taxels, 3), elements=st.floats(-1e3, 1e3)))
    grid = layout.to_grid(values)
    assert grid.shape == (3, *layout.grid_shape)
    assert np.all(grid[:, ~layout.mask] == 0)
    np.testing.assert_array_equal(layout.from_grid(grid), values)
