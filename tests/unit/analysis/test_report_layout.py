"""No legend or label of a report figure lies over a curve or over another label (bounding boxes)."""

from __future__ import annotations

import numpy as np
import pytest

from analysis import plotting as F
from analysis.report import document
from analysis.report import sections as S
from analysis.report.document import Section
from analysis.report.layout import label_collisions
from tendon_model import GripperDesign

_PNG = document.figure_to_png(F.empty_figure("x", (0.3, 0.3)))


@pytest.fixture(scope="module")
def report_figures():
    """The statics figures of the report, drawn from the paper design's real numbers, by key."""
    figs: dict[str, object] = {}
    mp = pytest.MonkeyPatch()

    def keep(self, key, title, caption, fig, wide=False):
        figs[key] = fig
        return Section.add_figure.__wrapped__(self, key, title, caption, _PNG, wide)

    keep.__wrapped__ = Section.add_figure
    mp.setattr(Section, "add_figure", keep)
    import tendon_model.statics as statics

    mp.setattr(statics, "box_reach", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("skipped")))
    ctx = S.ReportContext(design=GripperDesign.paper_optimum(), label="paper", quick=True)
    try:
        for key, _title, builder in S.SECTIONS:
            if key in ("transmission", "modes", "closing", "grasp-force", "ejection", "sensitivity"):
                builder(ctx, Section(key, key))
    finally:
        mp.undo()
    return figs


_KEYS = ("moment-arms", "mode-curve", "closing-path", "grasp-force", "state-map", "crawler-band")


@pytest.mark.slow
@pytest.mark.parametrize("key", _KEYS + ("elasticities", "sobol"))
def test_no_label_over_a_curve_or_another_label(report_figures, key):
    assert key in report_figures, sorted(report_figures)
    assert label_collisions(report_figures[key]) == []


def test_lift_heights_figure_has_no_collisions():
    rng = np.random.default_rng(0)
    objs = ("box:50x10", "box:50x30", "box:150x10", "box:150x30", "cyl:8", "cyl:20", "cyl:80")
    heights = {o: list(rng.uniform(0.0, 0.7, 4)) for o in objs}
    outcomes = {o: ["pinch", "pinch", "dropped", "ejected"] for o in objs}
    assert label_collisions(F.lift_heights_figure(heights, outcomes, cap=3.0)) == []


def test_the_check_sees_a_legend_over_a_curve_and_two_labels_on_each_other():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 3))
    ax = fig.subplots()
    x = np.linspace(0, 1, 50)
    ax.plot(x, np.full_like(x, 0.5), label="flat")
    ax.set_ylim(0, 1)
    ax.legend(loc="center")
    ax.text(0.1, 0.9, "first label")
    ax.text(0.12, 0.9, "second label")
    found = label_collisions(fig)
    assert any("legend covers the line 'flat'" in f for f in found), found
    assert any("'first label'" in f and "'second label'" in f for f in found), found
    ax.get_legend().remove()
    ax.texts[1].remove()
    assert label_collisions(fig) == []


@pytest.mark.slow
def test_filmstrip_titles_stay_apart_and_inside_the_figure():
    from planar_sim import TrialProtocol, run_trial
    from planar_sim.render import filmstrip_figure

    r = run_trial(
        GripperDesign.paper_optimum(), "box:150x30", TrialProtocol(lift_cap=0.06), seed=0, trace=True
    )
    for kw in ({}, dict(width=6.7, fontsize=10.5, title=False)):
        assert label_collisions(filmstrip_figure(r, **kw), within_figure=True) == []
