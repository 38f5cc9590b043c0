"""Draw-in reach (:func:`tendon_model.statics.box_reach`): geometry checked independently."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tendon_model import statics
from tendon_model.design import DesignBatch, GripperDesign
from tendon_model.errors import CrawlergripError
from tendon_model.kinematics import finger_points, palm_height_for_tip_clearance
from tendon_model.statics._model import as_paired
from tendon_model.statics.closing import parallel_posture
from tendon_model.statics.grasp import theta_M_for_face

PAPER = GripperDesign.paper_optimum()


def _segment_distance(a, b, y, x_lo, x_hi, n=20001):
    """Distance between segment a-b and the horizontal segment at height y (dense sampling)."""
    xs = np.linspace(x_lo, x_hi, n)
    p = np.stack([xs, np.full(n, y)], axis=-1)
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return float(np.min(np.linalg.norm(p - (a + t[:, None] * ab), axis=-1)))


def _rise_by_scan(design, w, h, clearance=1e-3):
    """Reference: first height at which the box top comes within t/2 of a PP axis or the palm."""
    db, _ = as_paired(design)
    th, _ = theta_M_for_face(db, np.array([[w / 2]]))
    q = parallel_posture(db, th)[0, 0]
    yp = float(palm_height_for_tip_clearance(design, q, clearance))
    fp = finger_points(design, q, yp)
    segs = [
        (fp.mp1, fp.ip1),
        (fp.mp2, fp.ip2),
        (np.array([-design.l_M / 2, yp]), np.array([design.l_M / 2, yp])),
    ]
    r = design.link_thickness / 2

    def clear(y):
        return all(_segment_distance(a, b, y, -w / 2, w / 2) > r for a, b in segs)

    # Raise the top face in 0.5 mm steps until it first touches, then bisect that step.
    lo = h
    assert clear(lo)
    while clear(lo + 5e-4):
        lo += 5e-4
        assert lo < yp, "the top face passed the palm"
    hi = lo + 5e-4
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if clear(mid) else (lo, mid)
    return lo - h


@pytest.mark.parametrize("box", statics.PAPER_BOXES)
def test_rise_matches_an_independent_scan(box):
    # Reference: bisection on the segment distance, sampled every 7.5 um along the box top;
    # box_reach samples each link every 0.05 mm, so 0.1 mm covers both.
    r = statics.box_reach(PAPER, boxes=[box])
    assert r.rise_needed[0] == pytest.approx(_rise_by_scan(PAPER, *box), abs=1e-4)


def test_shorter_dp_lowers_the_rise_by_the_same_length():
    # Exact: with the tip held at the same height, every point above the IP moves down with l_D.
    a = statics.box_reach(PAPER)
    b = statics.box_reach(dataclasses.replace(PAPER, l_D=PAPER.l_D - 0.02))
    np.testing.assert_allclose(a.rise_needed - b.rise_needed, 0.02, atol=1e-9)
    np.testing.assert_allclose(a.palm_height - b.palm_height, 0.02, atol=1e-9)
    np.testing.assert_array_equal(a.travel, b.travel)


def test_rise_is_bounded_by_the_palm():
    r = statics.box_reach(PAPER)
    bound = r.palm_height - PAPER.link_thickness / 2 - r.thicknesses
    assert np.all(r.rise_needed <= bound + 1e-12)
    assert set(r.touches) <= {"PP1", "PP2", "palm"}


def test_paper_design_cannot_draw_its_boxes_to_a_pp():
    # The finding behind docs/simulation.md: Table I's slider gives ~16 mm, the boxes need 43-65 mm.
    r = statics.box_reach(PAPER)
    assert not r.reachable.any()
    assert np.all(r.travel < 0.025) and np.all(r.rise_needed > 0.04)
    # Lower k_s with a long stroke gives the wide boxes enough travel.
    long = statics.box_reach(dataclasses.replace(PAPER, k_s=1000.0, x_max=0.075))
    assert long.reachable[3] and long.travel[3] > 0.045


def test_batch_matches_single_designs():
    d2 = dataclasses.replace(PAPER, l_D=0.05)
    rb = statics.box_reach(DesignBatch.from_designs([PAPER, d2]))
    for i, d in enumerate((PAPER, d2)):
        rs = statics.box_reach(d)
        np.testing.assert_array_equal(rb.rise_needed[i], rs.rise_needed)
        np.testing.assert_array_equal(rb.reachable[i], rs.reachable)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(boxes=[(0.05, -0.01)]), "thicknesses"),
        (dict(boxes=[(float("nan"), 0.01)]), "finite"),
        (dict(boxes=[0.05]), "pairs"),
        (dict(clearance=-1.0), "clearance"),
        (dict(mu_b=float("nan")), "mu_b"),
    ],
)
def test_bad_input_is_named(kw, match):
    with pytest.raises(CrawlergripError, match=match):
        statics.box_reach(PAPER, **kw)
