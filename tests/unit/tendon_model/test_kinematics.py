"""Kinematics against geometry written out by hand and against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_model import kinematics as kin
from tendon_model.design import DESIGN_SPACE, DesignBatch, GripperDesign
from tendon_model.errors import CrawlergripError, UnknownKeyError

PAPER = GripperDesign.paper_optimum()


def states(n: int, seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(0, 1.2, n),
            rng.uniform(0.5, 2.6, n),
            rng.uniform(0, 1.2, n),
            rng.uniform(0.5, 2.6, n),
            np.zeros(n),
        ]
    )


def test_initial_pose_geometry_by_hand():
    d = PAPER
    q0 = kin.initial_pose(d)
    np.testing.assert_allclose(q0, [0, 2 * math.pi / 3, 0, 2 * math.pi / 3, 0])
    np.testing.assert_allclose(np.degrees(kin.link_angles(d, q0)), [30, -90, 150, 270], atol=1e-12)
    fp = kin.finger_points(d, q0, y_palm=0.2)
    c30, s30 = math.cos(math.pi / 6), 0.5
    np.testing.assert_allclose(fp.mp1, [0.040, 0.2])
    np.testing.assert_allclose(fp.ip1, [0.040 + 0.092 * c30, 0.2 + 0.092 * s30], atol=1e-15)
    np.testing.assert_allclose(fp.tip1, [0.040 + 0.092 * c30, 0.2 + 0.046 - 0.074], atol=1e-15)
    np.testing.assert_allclose(fp.ip2, [-0.040 - 0.092 * c30, 0.246], atol=1e-15)
    np.testing.assert_allclose(fp.tip_centre2, [-0.040 - 0.092 * c30, 0.246 - 0.066], atol=1e-15)
    # the inner faces face each other: finger 1's at x - t/2, finger 2's at x + t/2
    p1 = kin.dp_inner_point(d, q0, 1, 0.03)
    p2 = kin.dp_inner_point(d, q0, 2, 0.03)
    assert p1[0] == pytest.approx(fp.ip1[0] - 0.008) and p2[0] == pytest.approx(-fp.ip1[0] + 0.008)
    ap = 0.080 + 2 * 0.092 * c30 - 0.016  # SPEC: l_M + 2 l_P cos(pi/6) - t
    assert float(kin.aperture(d, q0)) == pytest.approx(ap, rel=1e-13)
    assert float(kin.aperture_parallel(d, 0.0)) == pytest.approx(ap, rel=1e-13)
    # lowest DP point: the tip arc's bottom, l_D below the IP
    np.testing.assert_allclose(kin.fingertip_height(d, q0, 0.0), [0.046 - 0.074] * 2, atol=1e-15)
    assert float(kin.palm_height_for_tip_clearance(d, q0, 0.001)) == pytest.approx(0.001 + 0.074 - 0.046)


def test_pp_inner_face_is_on_the_flexion_side():
    d = PAPER
    q0 = kin.initial_pose(d)
    p = kin.pp_inner_point(d, q0, 1, 0.0)
    # PP of finger 1 points 30 deg up-right; its inner normal points down-right
    np.testing.assert_allclose(p, [0.040 + 0.008 * 0.5, -0.008 * math.cos(math.pi / 6)], atol=1e-15)


@pytest.mark.parametrize("theta_M", [0.0, 0.3, 0.7, 1.0])
def test_aperture_parallel_matches_segment_distance(theta_M):
    d = PAPER
    q = np.array([theta_M, d.theta_ofs - theta_M, theta_M, d.theta_ofs - theta_M, 0.0])
    gap = float(kin.aperture_parallel(d, theta_M))
    assert gap > 0  # these postures leave the faces apart
    assert float(kin.aperture(d, q)) == pytest.approx(gap, rel=1e-12)


def test_aperture_is_zero_when_faces_cross():
    # a short, narrow hand flexed far (beyond the workspace) so the DPs cross
    d = PAPER.replace(l_P=0.060, l_M=0.040)
    q = np.array([2.0, 1.03, 1.99, 0.72, 0.0])
    a = kin.dp_inner_point(d, q, 1, np.array([0.0, d.l_D - d.tip_radius]))
    b = kin.dp_inner_point(d, q, 2, np.array([0.0, d.l_D - d.tip_radius]))
    # independent crossing test by solving the 2x2 system of the two segments
    M = np.column_stack([a[1] - a[0], b[0] - b[1]])
    st_ = np.linalg.solve(M, b[0] - a[0])
    crossing = bool(np.all((st_ > 0) & (st_ < 1)))
    assert crossing
    assert float(kin.aperture(d, q)) == 0.0


@pytest.mark.parametrize("finger", [1, 2])
@pytest.mark.parametrize("link", ["P", "D"])
@pytest.mark.parametrize("side", ["inner", "axis", "outer"])
def test_contact_jacobian_matches_finite_differences(finger, link, side):
    d = PAPER
    h = 1e-6
    joints = (0, 1) if finger == 1 else (2, 3)
    for q in states(6):
        J = kin.contact_jacobian(d, q, finger, link, 0.031, side)
        for j, k in enumerate(joints):
            e = np.zeros(5)
            e[k] = h
            fd = (
                kin.link_point(d, q + e, finger, link, 0.031, side)
                - kin.link_point(d, q - e, finger, link, 0.031, side)
            ) / (2 * h)
            # central differences of sin/cos at h = 1e-6 m-scale: error ~1e-12
            np.testing.assert_allclose(J[:, j], fd, atol=1e-9)


def test_contact_jacobian_at_a_singular_pose():
    # Fully stretched finger (DP in line with PP): the Jacobian of the tip is rank 1.
    d = PAPER
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    J = kin.contact_jacobian(d, q, 1, "D", d.l_D, "axis")
    assert np.linalg.matrix_rank(J, tol=1e-12) == 1


def test_fingertip_height_over_dense_outline():
    # compare with the minimum over a densely sampled DP outline
    d = PAPER.replace(tip_radius=0.006)  # arc narrower than the link, so corners matter
    t, rho = d.link_thickness, d.tip_radius
    for q in states(20, seed=8):
        low = kin.fingertip_height(d, q, 0.1)
        for f in (1, 2):
            s = np.linspace(0, d.l_D - rho, 200)
            pts = [kin.link_point(d, q, f, "D", s, side, 0.1) for side in ("inner", "outer")]
            aD = kin.link_angles(d, q)[1 if f == 1 else 3]
            u = np.array([np.cos(aD), np.sin(aD)])
            n = np.array([u[1], -u[0]]) if f == 1 else np.array([-u[1], u[0]])
            c = (
                kin.finger_points(d, q, 0.1).tip_centre1
                if f == 1
                else kin.finger_points(d, q, 0.1).tip_centre2
            )
            phi = np.linspace(-np.pi / 2, np.pi / 2, 2001)
            arc = c + rho * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * n)
            end = np.array([c + t / 2 * n, c - t / 2 * n])
            ref = min(pts[0][:, 1].min(), pts[1][:, 1].min(), arc[:, 1].min(), end[:, 1].min())
            # the dense arc sampling resolves the minimum to rho*(1-cos(pi/2000)) ~ 1e-8 m
            assert low[f - 1] == pytest.approx(ref, abs=1e-8)


def test_batch_broadcasting():
    B = DesignBatch.from_vectors(DESIGN_SPACE.sample(4, seed=2, method="random"))
    qs = states(6).reshape(2, 3, 5)
    assert kin.link_angles(B, qs).shape == (4, 2, 3, 4)
    fp = kin.finger_points(B, qs, y_palm=0.1)
    assert fp.tip2.shape == (4, 2, 3, 2)
    assert kin.aperture(B, qs).shape == (4, 2, 3)
    assert kin.fingertip_height(B, qs).shape == (4, 2, 3, 2)
    assert kin.contact_jacobian(B, qs, 1, "D", 0.02).shape == (4, 2, 3, 2, 2)
    assert kin.initial_pose(B).shape == (4, 5)
    assert kin.aperture_parallel(B, np.zeros(7)).shape == (4, 7)
    for i, d in enumerate(B):
        np.testing.assert_allclose(kin.finger_points(B, qs, 0.1).tip1[i], kin.finger_points(d, qs, 0.1).tip1)
        np.testing.assert_allclose(kin.aperture(B, qs)[i], kin.aperture(d, qs))


def test_bad_inputs():
    with pytest.raises(CrawlergripError, match="q must have shape"):
        kin.link_angles(PAPER, np.zeros(3))
    with pytest.raises(UnknownKeyError, match="unknown finger 3"):
        kin.dp_inner_point(PAPER, np.zeros(5), 3, 0.0)
    with pytest.raises(UnknownKeyError, match="unknown link side 'middle'"):
        kin.link_point(PAPER, np.zeros(5), 1, "D", 0.0, side="middle")
    with pytest.raises(UnknownKeyError, match="unknown link 'X'"):
        kin.link_point(PAPER, np.zeros(5), 1, "X", 0.0)


@settings(max_examples=30, deadline=None)
@given(u=st.lists(st.floats(0, 1), min_size=8, max_size=8), tm=st.floats(0, 1.2))
def test_mirror_symmetry(u, tm):
    # Equal joint angles on both fingers give mirror-image points.
    d = GripperDesign.from_vector(DESIGN_SPACE.from_unit(np.array([u]))[0])
    q = np.array([tm, d.theta_ofs - tm + 0.2, tm, d.theta_ofs - tm + 0.2, 0.0])
    fp = kin.finger_points(d, q, 0.05)
    for a, b in ((fp.ip1, fp.ip2), (fp.tip1, fp.tip2), (fp.tip_centre1, fp.tip_centre2)):
        np.testing.assert_allclose(a, b * [-1, 1], atol=1e-14)
    h = kin.fingertip_height(d, q, 0.05)
    assert h[0] == pytest.approx(h[1], abs=1e-14)
