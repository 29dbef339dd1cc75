"""The paper-figure plots (sedtrack.reporting.paper_figures): event labels stay legible."""

from __future__ import annotations

import itertools
import math

import matplotlib.pyplot as plt
import pytest
from matplotlib.text import Annotation, Text

from sedtrack.reporting import paper_figures as figures


def _labels(number: int, closure: str = "paper"):
    fig = figures.FIGURES[number]
    results = figures.simulate_figure(fig, closure)
    panels, plotter = figures.PLOTTERS[fig.kind]
    f, axes = plt.subplots(1, panels, figsize=(6.2 * panels, 4.2), squeeze=False)
    plotter(list(axes[0]), results, fig)
    f.tight_layout()
    f.canvas.draw()
    notes = [a for ax in f.axes for a in ax.texts if isinstance(a, Annotation)]
    return [results[label] for label in fig.marked_runs], notes, f


@pytest.mark.parametrize("number", [4, 10])
def test_event_labels_do_not_overlap(number):
    """Figure 4 has LC/CS 1° apart and CSL/CL 3° apart, figure 10 four events within 2°:
    every label of the marked runs is drawn, at its event, and no two label boxes meet."""
    runs, notes, f = _labels(number)
    try:
        expected = sorted(
            (math.degrees(ev.theta), ev.label)
            for res in runs
            for ev in res.events.itertuples()
            if ev.label not in ("IC", "END")
        )
        drawn = sorted((a.xy[0], a.get_text()) for a in notes)
        assert [lab for _, lab in drawn] == [lab for _, lab in expected]
        assert all(abs(d[0] - e[0]) < 1e-9 for d, e in zip(drawn, expected, strict=True))
        renderer = f.canvas.get_renderer()
        # the text of each label (an Annotation's own extent includes its leader line)
        boxes = [Text.get_window_extent(a, renderer) for a in notes]
        for a, b in itertools.combinations(boxes, 2):
            assert not a.overlaps(b)
        page = f.bbox
        assert all(page.contains(b.x0, b.y0) and page.contains(b.x1, b.y1) for b in boxes)
    finally:
        plt.close(f)
