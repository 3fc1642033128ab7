"""The Wilson interval of a success count and the paired sign test: known values, properties, bad counts."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.evaluation.intervals import interval_text, sign_test_p, wilson_interval


@pytest.mark.parametrize(("successes", "trials", "low", "high"), [
    (8, 10, 0.4902, 0.9433),
    (0, 10, 0.0, 0.2775),      # none: the upper bound of the "rule of three" kind
    (43, 48, 0.7783, 0.9547),  # the untrained objects' push where interpolation fails (issue 6)
])
def test_known_intervals(successes: int, trials: int, low: float, high: float) -> None:
    assert wilson_interval(successes, trials) == pytest.approx((low, high), abs=1e-4)


counts = st.integers(min_value=1, max_value=5000).flatmap(
    lambda n: st.tuples(st.integers(min_value=0, max_value=n), st.just(n)))


@given(counts)
def test_the_interval_holds_the_observed_rate_inside_zero_and_one(count: tuple[int, int]) -> None:
    s, n = count
    lo, hi = wilson_interval(s, n)
    assert 0.0 <= lo <= s / n <= hi <= 1.0 and lo < hi


@given(counts)
def test_failures_mirror_successes(count: tuple[int, int]) -> None:
    s, n = count
    lo, hi = wilson_interval(s, n)
    mirrored = wilson_interval(n - s, n)
    assert mirrored == pytest.approx((1 - hi, 1 - lo), abs=1e-12)


@given(st.integers(min_value=1, max_value=200), st.integers(min_value=0, max_value=10))
def test_more_trials_at_the_same_rate_narrow_it(n: int, k: int) -> None:
    s = min(k, n)
    lo, hi = wilson_interval(s, n)
    lo4, hi4 = wilson_interval(4 * s, 4 * n)
    assert hi4 - lo4 < hi - lo


def test_no_trials_say_nothing_and_bad_counts_are_refused() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    for bad in ((-1, 5), (6, 5), (1, -1)):
        with pytest.raises(ValueError, match="successes <= trials"):
            wilson_interval(*bad)
    with pytest.raises(ValueError, match="z must be positive"):
        wilson_interval(1, 2, z=float("nan"))


def test_the_text_rounds_outwards() -> None:
    assert interval_text(43, 48) == "43/48 (77-96%)"
    assert interval_text(5, 5) == "5/5 (56-100%)" and interval_text(0, 0) == "0/0 (0-100%)"


def test_known_sign_tests() -> None:
    assert sign_test_p(0, 0) == 1.0 and sign_test_p(5, 5) == 1.0
    assert sign_test_p(0, 29) == pytest.approx(2 / 2**29)  # item 21's fresh pushes
    assert sign_test_p(4, 19) == pytest.approx(0.0026, abs=1e-4)
    assert sign_test_p(700, 700) == 1.0 and sign_test_p(600, 900) < 1e-12  # past a float's 2**1023
    with pytest.raises(ValueError, match="counts >= 0"):
        sign_test_p(-1, 3)


@given(st.integers(min_value=0, max_value=60), st.integers(min_value=0, max_value=60))
def test_the_sign_test_is_symmetric_and_a_more_uneven_split_is_less_likely(a: int, b: int) -> None:
    p = sign_test_p(a, b)
    assert 0 < p <= 1 and p == sign_test_p(b, a)
    if a < b:
        assert sign_test_p(a, b + 1) < p
