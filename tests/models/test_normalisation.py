"""Min-max normalisation and its JSON form shared with handsdk.data."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.data.normalize import Normalizer
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.normalisation import Normalisation


@settings(max_examples=30, deadline=None)
@given(arrays(np.float64, (5, 8), elements=st.floats(-3, 3)), arrays(np.float64, 8, elements=st.floats(-3, 3)))
def test_normalise_then_denormalise_is_identity(data: np.ndarray, x: np.ndarray) -> None:
    norm = Normalisation.fit({"joints": data})
    back = norm.denormalise("joints", norm.normalise("joints", x))
    lo, hi = norm.bounds("joints")  # type: ignore[misc]
    live = (hi - lo) > 1e-6
    np.testing.assert_allclose(back[live], x[live], atol=1e-6)
    inside = norm.normalise("joints", data)
    assert np.all(inside >= -1 - 1e-9) and np.all(inside <= 1 + 1e-9)


def test_reads_the_dataset_normalizer_json_and_agrees() -> None:
    rng = np.random.default_rng(0)
    raw = {"joints": rng.normal(size=(50, 8)), "wrench": rng.normal(size=(50, 12)),
           "tactile": rng.normal(size=(50, 2, 24, 3))}
    theirs = Normalizer.fit(raw)
    ours = Normalisation.model_validate(json.loads(json.dumps(theirs.to_dict())))
    for key in raw:
        np.testing.assert_allclose(ours.normalise(key, raw[key][3]), theirs.normalise(key, raw[key][3]))
    assert np.array_equal(ours.normalise("task", [0.5]), [0.5])  # passed through


def test_bad_shapes_and_keys_are_refused() -> None:
    with pytest.raises(ConfigurationError):
        Normalisation.from_arrays(joints=(np.zeros(7), np.ones(7)))
    with pytest.raises(ConfigurationError):
        Normalisation.from_arrays(velocity=(np.zeros(8), np.ones(8)))
