"""Statistical error against ensemble size: relative spread ~ c / sqrt(realizations N)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Two-sided 95 % quantile of the normal distribution (scipy.stats.norm.ppf(0.975)), to the
# 7 digits the study's intervals and seed counts use.
Z95 = 1.959964


def fit_constant(sizes: Sequence[float], spreads: Sequence[float]) -> float:
    """c of spread = c / sqrt(size) (size = realizations x N), least squares in log space
    (the geometric mean of spread x sqrt(size)); NaN without finite positive data."""
    sizes, spreads = np.asarray(sizes, dtype=float), np.asarray(spreads, dtype=float)
    ok = np.isfinite(spreads) & (spreads > 0) & (sizes > 0)
    if not ok.any():
        return math.nan
    return float(np.exp(np.mean(np.log(spreads[ok] * np.sqrt(sizes[ok])))))


def slope(sizes: Sequence[float], spreads: Sequence[float]) -> float:
    """Measured exponent of spread ~ size^slope (-1/2 for independent statistical noise)."""
    sizes, spreads = np.asarray(sizes, dtype=float), np.asarray(spreads, dtype=float)
    ok = np.isfinite(spreads) & (spreads > 0) & (sizes > 0)
    if ok.sum() < 2 or np.unique(sizes[ok]).size < 2:
        return math.nan
    return float(np.polyfit(np.log(sizes[ok]), np.log(spreads[ok]), 1)[0])
