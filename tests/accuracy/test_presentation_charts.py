"""Tick labels of the accuracy charts' log axes never overlap, whatever the span."""

import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from biaxial.accuracy.presentation import _log_ticks  # noqa: E402


@pytest.mark.parametrize(("low", "high"), [(8e-5, 2.7e-3), (7e-5, 1.4e-2), (2e-4, 9e-4),
                                           (3e-3, 5e-3), (1e-6, 1.0)])
def test_log_tick_labels_of_a_narrow_panel_do_not_overlap(low, high):
    fig, ax = plt.subplots(figsize=(2.2, 2.0))  # a panel of a five-panel chart
    ax.set_xscale("log")
    ax.set_xlim(low, high)
    _log_ticks(ax.xaxis, low, high)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = sorted((label.get_window_extent(renderer) for label in ax.get_xticklabels()
                    if label.get_visible() and label.get_text()), key=lambda b: b.x0)
    plt.close(fig)
    assert len(boxes) >= 2  # at least two labelled ticks
    gaps = [right.x0 - left.x1 for left, right in itertools.pairwise(boxes)]
    assert min(gaps) > 2.0  # pixels between neighbouring labels
