"""Tracking metrics in Python, with SPEC's sequential formula (same bits as navctl_mse in C)."""
import math
from typing import Iterable, Tuple


def mse_and_max(errors: Iterable[float], divisor: float) -> Tuple[float, float]:
    """(sum of e*e in order) / divisor and max |e|; errors e[2..K+1] of one iteration, divisor K."""
    total = 0.0
    peak = 0.0
    count = 0
    for e in errors:
        e = float(e)
        total = total + e * e
        a = math.fabs(e)
        if a > peak:
            peak = a
        count += 1
    if count == 0 or not divisor > 0:
        raise ValueError("mse needs at least one error and a positive divisor")
    return total / divisor, peak
