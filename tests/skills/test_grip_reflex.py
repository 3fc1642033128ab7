"""The grip reflex: squeeze on while a pad is light, keep it, never past its cap."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.hands import allegro
from handsdk.interfaces import HandState, Observation
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import TactileFrame
from handsdk.skills.grip_reflex import GripReflex

CLOSING = list(allegro.CLOSING_JOINTS)
OTHERS = [j for j in range(16) if j not in CLOSING]


def pressed(index: float, thumb: float, pads: tuple[str, ...] = ("index", "thumb")) -> Observation:
    """An observation whose pads read ``index`` and ``thumb`` N of normal force in all."""
    def frame(name: str, total: float) -> TactileFrame:
        forces = np.zeros((24, 3))
        forces[:, 2] = total / 24
        return TactileFrame(0.0, name, np.zeros((24, 3)), forces, "seed_fingertip_24")
    totals = {"index": index, "thumb": thumb}
    return Observation(0.0, HandState(0.0, "hand", np.zeros(16), np.zeros(16)),
                       {p: frame(p, totals[p]) for p in pads})


def test_a_light_pad_squeezes_the_closing_joints_only_and_the_squeeze_stays() -> None:
    reflex, target = GripReflex(floor=0.1, rate=0.001, most=0.01), np.full(16, 0.3)
    first = reflex(pressed(0.5, 0.02), target)  # the thumb is light
    np.testing.assert_allclose(first[CLOSING], 0.301)
    np.testing.assert_allclose(first[OTHERS], 0.3)
    assert np.all(target == 0.3)  # the caller's target is not touched
    again = reflex(pressed(0.5, 0.5), target)  # pressed again: no more squeeze, but what was added stays
    np.testing.assert_allclose(again[CLOSING], 0.301)
    for _ in range(30):
        out = reflex(pressed(0.0, 0.0), target)
    np.testing.assert_allclose(out[CLOSING], 0.31)  # capped at ``most``
    reflex.reset()
    np.testing.assert_allclose(reflex(pressed(0.5, 0.5), target), target)


def test_a_missing_tactile_array_counts_as_light() -> None:
    assert GripReflex().light(pressed(0.5, 0.5, pads=("index",)))
    assert not GripReflex().light(pressed(0.5, 0.5))


@pytest.mark.parametrize("field", ["floor", "rate", "most"])
@pytest.mark.parametrize("value", [0.0, -0.1, float("nan"), float("inf")])
def test_settings_that_are_not_positive_finite_are_refused(field: str, value: float) -> None:
    with pytest.raises(ConfigurationError, match=field):
        GripReflex(**{field: value})


@given(st.lists(st.tuples(st.floats(0, 1), st.floats(0, 1)), max_size=60),
       st.floats(0.01, 0.5), st.floats(1e-4, 1e-2), st.floats(1e-3, 0.1))
def test_the_squeeze_counts_the_light_steps_up_to_its_cap(readings: list[tuple[float, float]], floor: float,
                                                          rate: float, most: float) -> None:
    reflex, added = GripReflex(floor=floor, rate=rate, most=most), []
    for index, thumb in readings:
        out = reflex(pressed(index, thumb), np.zeros(16))
        added.append(out[CLOSING[0]])
        assert out[CLOSING[1]] == out[CLOSING[0]] and not np.any(out[OTHERS])
    as_read = [min(float(np.sum(np.full(24, x / 24))) for x in pair) for pair in readings]
    light = sum(total < floor for total in as_read)
    assert np.all(np.diff(added) >= 0)
    assert reflex.added == pytest.approx(min(light * rate, most), rel=1e-9, abs=1e-12)
