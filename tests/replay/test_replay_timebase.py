from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.replay import ReplayTimebase


@given(st.lists(st.floats(0.001, 0.1), min_size=1, max_size=30))
def test_ticks_walk_the_recorded_steps_then_time_goes_on(dts: list[float]) -> None:
    times = np.concatenate([[0.0], np.cumsum(dts)])
    tb = ReplayTimebase(times)
    seen = [tb.now()]
    for _ in range(len(dts)):
        tb.tick(0.01)
        seen.append(tb.now())
    assert seen == list(times) and not tb.is_finished
    tb.tick(0.01)
    assert tb.is_finished and tb.now() == pytest.approx(times[-1] + 0.01)
    tb.rewind()
    assert tb.now() == 0.0 and tb.step == 0


def test_empty_recording_is_refused() -> None:
    with pytest.raises(ValueError):
        ReplayTimebase(np.array([]))
