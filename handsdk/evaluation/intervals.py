"""How sure a success count is: the Wilson score interval of a binomial proportion, and the sign
test for two controllers run on the same trials.

Where interpolation fails, a controller is judged on a few dozen trials, and one trial moves the
rate by two or three points: 43 of 48 is 89.6%, and its 95% interval runs from 77.8% to 95.5%. The
evaluation reports the interval beside each count so a rate just under (or over) a goal is read
for what it is. Wilson's interval (Wilson, JASA 1927) stays inside [0, 1] and keeps its coverage
near the nominal level at small counts and rates near 0 or 1, where the normal approximation
does not (Brown, Cai and DasGupta, Statistical Science 2001).

>>> lo, hi = wilson_interval(8, 10)
>>> round(lo, 3), round(hi, 3)
(0.49, 0.943)

Two controllers on the same offsets differ only on the trials one wins and the other loses; the
trials both win or both lose say nothing about which is better. The exact sign test (McNemar's
test in its exact form) asks how likely a split at least this uneven is if either were as likely
to win each such trial:

>>> round(sign_test_p(16, 5), 3)  # 16 trials only A succeeds in, 5 only B
0.027
"""

from __future__ import annotations

import math

from handsdk.interfaces.errors import ConfigurationError

Z_95 = 1.959963984540054  # the standard normal's 97.5% quantile: a two-sided 95% interval


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """The (low, high) bounds on the success probability behind ``successes`` of ``trials``.

    No trials say nothing: (0, 1).

    Raises:
        ConfigurationError: a negative count, more successes than trials, or ``z`` not positive.
    """
    if trials < 0 or successes < 0 or successes > trials:
        raise ConfigurationError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if not z > 0:
        raise ConfigurationError(f"z must be positive, got {z}")
    if trials == 0:
        return 0.0, 1.0
    rate, z2 = successes / trials, z * z
    centre = (rate + z2 / (2 * trials)) / (1 + z2 / trials)
    half = z * math.sqrt(rate * (1 - rate) / trials + z2 / (4 * trials * trials)) / (1 + z2 / trials)
    # at 0 or all successes the bound is exactly the count's rate, which rounding can miss
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def interval_text(successes: int, trials: int) -> str:
    """``"43/48 (77-96%)"``: a count with its 95% interval, in whole percent rounded outwards."""
    lo, hi = wilson_interval(successes, trials)
    return f"{successes}/{trials} ({math.floor(100 * lo)}-{math.ceil(100 * hi)}%)"


def sign_test_p(only_a: int, only_b: int) -> float:
    """Two-sided exact sign test on the discordant trials: ``only_a`` won by A alone, ``only_b`` by
    B alone. 1.0 when there are none.

    Raises:
        ConfigurationError: a negative count.
    """
    if only_a < 0 or only_b < 0:
        raise ConfigurationError(f"need counts >= 0, got {only_a} and {only_b}")
    n, k = only_a + only_b, min(only_a, only_b)
    tail: int = sum(math.comb(n, i) for i in range(k + 1))
    return min(1.0, 2 * tail / (1 << n))  # int / int: fine for any n, where float(2**n) overflows past 1023
