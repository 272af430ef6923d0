"""Binomial rates and their intervals (private module).

The 95 % interval of a rate is Wilson's score interval (E. B. Wilson, "Probable inference,
the law of succession, and statistical inference", J. Am. Stat. Assoc. 22 (1927) 209-212,
doi:10.1080/01621459.1927.10502953); see :mod:`fewbeam.campaign._analysis`.
"""

from __future__ import annotations

import math

__all__ = ["Z95", "wilson_interval"]

Z95 = 1.959963984540054


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``(nan, nan)`` when ``n = 0``).

    Examples
    --------
    >>> lo, hi = wilson_interval(0, 200)
    >>> lo, round(hi, 4)
    (0.0, 0.0188)
    >>> [round(x, 4) for x in wilson_interval(50, 100)]
    [0.4038, 0.5962]
    """
    if n <= 0:
        return (math.nan, math.nan)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)
