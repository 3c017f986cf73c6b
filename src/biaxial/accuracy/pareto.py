"""Pareto fronts of error against cost."""

from __future__ import annotations

import numpy as np


def pareto_front(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Boolean mask of the points no other point beats in both cost and error.

    A point is dominated when another is at most as costly and at most as wrong, and strictly
    better in one of the two. NaN errors are never on the front.
    """
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    valid = np.isfinite(cost) & np.isfinite(error)
    front = valid.copy()
    for i in np.flatnonzero(valid):
        others = valid & (cost <= cost[i]) & (error <= error[i]) & (
            (cost < cost[i]) | (error < error[i]))
        front[i] = not others.any()
    return front
