"""MuJoCo as the trial's engine (:mod:`planar_sim.mujoco_world`): the model, its start, determinism, failure.

References: the hand's pose from :func:`tendon_model.kinematics.finger_points`, the
belt's surface speed from its slide speed, the same result from the same seed. The
whole module skips without the ``mujoco`` package.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from planar_sim.crawler import BELT_PROUD  # noqa: E402
from planar_sim.engine import MujocoSettings, engine_settings  # noqa: E402
from planar_sim.mujoco_world import MujocoEngine, mjcf  # noqa: E402
from planar_sim.objects import parse_object  # noqa: E402
from planar_sim.protocol import TrialProtocol  # noqa: E402
from planar_sim.trial import run_trial  # noqa: E402
from tendon_model.design import GripperDesign  # noqa: E402
from tendon_model.errors import ArgumentError, UnknownKeyError  # noqa: E402
from tendon_model.kinematics import finger_points  # noqa: E402

PAPER = GripperDesign.paper_optimum()
#: A DP whose tip radius differs from half the link thickness (a box and a sphere, not a capsule).
FAT_TIP = dataclasses.replace(PAPER, tip_radius=0.01)


@pytest.mark.parametrize(
    ("design", "spec", "protocol"),
    [
        (PAPER, "box:50x10", TrialProtocol()),
        (PAPER, "box:150x30", TrialProtocol(crawler_blocked=True)),
        (PAPER, "cyl:80", TrialProtocol(static_object=True, ground=False, gravity=False)),
        (PAPER, "poly:0,0;40,0;20,30", TrialProtocol()),
        (FAT_TIP, "cyl:20", TrialProtocol(placement_offset=0.01)),
    ],
)
def test_generated_mjcf_loads_with_the_expected_joints(design, spec, protocol):
    """The MJCF of a trial's world loads in MuJoCo, with the joints the docstring of ``mjcf`` names."""
    obj = parse_object(spec)
    m = mujoco.MjModel.from_xml_string(mjcf(design, obj, protocol))
    names = {m.joint(i).name for i in range(m.njnt)}
    assert {"palm_z", "MP1", "IP1", "MP2", "IP2"} <= names
    assert ("belt" in names) == (not protocol.crawler_blocked)
    assert ("obj_x" in names) == (not protocol.static_object)
    assert m.ntendon == 2
    assert m.opt.timestep == pytest.approx(protocol.dt / MujocoSettings().substeps)


def test_mjcf_of_the_hand_alone_loads():
    """Without an object (what an export of the hand needs): the hand over the ground."""
    m = mujoco.MjModel.from_xml_string(mjcf(PAPER, None))
    assert m.body("palm").id > 0 and all(m.body(i).name != "object" for i in range(m.nbody))


@pytest.mark.parametrize("design", [PAPER, FAT_TIP], ids=["paper", "tip_radius_10mm"])
def test_state_after_build_is_the_open_hand_of_the_kinematics(design):
    """After the build the joints are at the open pose (theta_M = 0, theta_I = theta_ofs), and the
    IPs and the DP tip-arc centres, as MuJoCo places its bodies and geoms, are where
    tendon_model.kinematics puts them (1e-9 m: round-off of the chained transforms)."""
    obj = parse_object("box:50x10")
    eng = MujocoEngine(design, obj, TrialProtocol(), MujocoSettings())
    st, si = eng.state, eng.state_index
    th = design.theta_ofs
    qM1 = th - math.pi / 2 - st[si("pp1", "angle")]
    qI1 = st[si("pp1", "angle")] - st[si("dp1", "angle")]
    qM2 = st[si("pp2", "angle")] - (1.5 * math.pi - th)
    qI2 = st[si("dp2", "angle")] - st[si("pp2", "angle")]
    assert (qM1, qM2) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert (qI1, qI2) == pytest.approx((th, th), abs=1e-12)
    ref = finger_points(design, np.array([0.0, th, 0.0, th, 0.0]), eng.y_palm0)
    m, d = eng.model, eng.data
    for i, (ip, centre) in enumerate(((ref.ip1, ref.tip_centre1), (ref.ip2, ref.tip_centre2)), start=1):
        assert d.xpos[m.body(f"dp{i}").id][[0, 2]] == pytest.approx(ip, abs=1e-9)
        tip_geom = f"DP{i}_tip" if design.tip_radius != design.link_thickness / 2 else None
        if tip_geom is not None:
            got = d.geom_xpos[m.geom(tip_geom).id][[0, 2]]
        else:  # a capsule: the end of its axis away from the IP is the tip-arc centre
            g = m.geom(f"DP{i}").id
            half = d.geom_xmat[g].reshape(3, 3)[[0, 2], 2] * m.geom_size[g][1]
            ends = (d.geom_xpos[g][[0, 2]] + half, d.geom_xpos[g][[0, 2]] - half)
            got = max(ends, key=lambda e: float(np.hypot(*(e - ip))))
        assert got == pytest.approx(centre, abs=1e-9)
        # the same points through the engine's state (mm)
        a = st[si(f"dp{i}", "angle")]
        x, y = st[si(f"dp{i}", "x")], st[si(f"dp{i}", "y")]
        assert (x * 1e-3, y * 1e-3) == pytest.approx(tuple(ip), abs=1e-9)
        c = eng.tip_centre
        assert ((x + c * math.cos(a)) * 1e-3, (y + c * math.sin(a)) * 1e-3) == pytest.approx(
            tuple(centre), abs=1e-9
        )
    assert eng.y_palm0 * 1e3 == pytest.approx(st[si("palm", "y")])
    assert st[si("object", "y")] == pytest.approx(obj.rest_height() * 1e3)
    # the belt tip arc, on DP2's tip-arc centre
    assert d.xpos[m.body("belt_tip").id][[0, 2]] == pytest.approx(ref.tip_centre2, abs=1e-9)


def test_belt_surface_runs_round_the_tip_at_the_belt_speed():
    """With the belt sliding towards the palm at v (and the tip disc turning as the equality ties it),
    the arc's surface moves at v along the arc everywhere: towards the IP on the inner side, across
    the DP at the tip, away from the IP on the outer side, i.e. on from the inner face round the tip."""
    eng = MujocoEngine(PAPER, parse_object("box:50x10"), TrialProtocol(), MujocoSettings())
    m, d = eng.model, eng.data
    r = PAPER.tip_radius + BELT_PROUD
    v = 0.1
    d.qvel[:] = 0.0
    d.qvel[m.joint("belt").dofadr[0]] = -v
    d.qvel[m.joint("belt_tip").dofadr[0]] = -v / r
    mujoco.mj_forward(m, d)
    b = m.body("belt_tip").id
    rot_dp = d.xmat[m.body("dp2").id].reshape(3, 3)
    for local, want in (((0, 0, r), (-v, 0, 0)), ((r, 0, 0), (0, 0, v)), ((0, 0, -r), (v, 0, 0))):
        point = d.xpos[b] + d.xmat[b].reshape(3, 3) @ np.array(local, dtype=float)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jac(m, d, jac, None, point, b)
        assert rot_dp.T @ (jac @ d.qvel) == pytest.approx(want, abs=1e-12)
    # the equality holds at the start (both at zero)
    assert np.all(np.abs(d.efc_pos[d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]) < 1e-12)


def test_same_seed_same_result_bit_for_bit():
    """Two runs of one trial, and a run in a fresh process, give the same fingerprint; another seed
    draws another disturbance and ends elsewhere."""
    a = run_trial("paper", "box:50x30", seed=3, trace=True, engine="mujoco")
    b = run_trial("paper", "box:50x30", seed=3, trace=True, engine="mujoco")
    assert a.outcome in ("pinch", "power") and a.lift_height > 0.05
    assert a.fingerprint() == b.fingerprint()
    for name in a.traces:
        assert np.array_equal(a.traces[name], b.traces[name])
    code = (
        "import json; from planar_sim.trial import run_trial; "
        "r = run_trial('paper', 'box:50x30', seed=3, engine='mujoco'); "
        "print(json.dumps([r.lift_height, r.steps, r.crawler_travel, r.contact_forces]))"
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert json.loads(out.stdout) == [a.lift_height, a.steps, a.crawler_travel, a.contact_forces]
    c = run_trial("paper", "box:50x30", seed=4, engine="mujoco")
    assert (c.lift_height, c.steps) != (a.lift_height, a.steps)
    assert a.engine == "mujoco" and a.engine_settings == MujocoSettings().to_dict()


@pytest.mark.parametrize(
    ("protocol", "reason"),
    [
        # links of 1 g/m^3 under the tendon's torques: MuJoCo's accelerations overflow at once
        (TrialProtocol(finger_density=1e-3), "mjWARN_BADQACC"),
        # a 1000 m/s lift under 1e6 N/m of disturbance flings the object off
        (TrialProtocol(lift_speed=1e3, c_F=1e6), "object speed"),
    ],
    ids=["massless_links", "absurd_lift"],
)
def test_unphysical_run_is_invalid_and_never_scored(protocol, reason, tmp_path, monkeypatch):
    """A run that blows up is reported invalid with the reason, scores 0, and (MuJoCo's own warning
    handler would append to MUJOCO_LOG.TXT in the working directory) leaves no file behind."""
    monkeypatch.chdir(tmp_path)
    r = run_trial("paper", "box:50x30", protocol, engine="mujoco")
    assert r.outcome == "invalid" and not r.valid
    assert reason in r.invalid_reason
    assert r.lift_height == 0.0
    assert list(tmp_path.iterdir()) == []


def test_belt_tip_tangential_changes_nothing_in_mujoco():
    """MuJoCo's belt always runs round the tip (its tip disc), so Pymunk's opt-in approximation of
    that is already met: the same trial, step for step, with and without it."""
    a = run_trial("paper", "box:50x10", TrialProtocol(belt_tip_tangential=True), trace=True, engine="mujoco")
    b = run_trial("paper", "box:50x10", TrialProtocol(), trace=True, engine="mujoco")
    assert a.protocol["belt_tip_tangential"] and not b.protocol["belt_tip_tangential"]
    fa, fb = a.fingerprint(), b.fingerprint()
    fa.pop("protocol"), fb.pop("protocol")
    assert fa == fb


@pytest.mark.parametrize(
    ("field", "value", "bound"),
    [
        ("substeps", 0, "[1, 1000]"),
        ("iterations", 2.5, "integer"),
        ("noslip_iterations", -1, "[0, 1000]"),
        ("contact_timeconst", 0.0, "(0, 1e6)"),
        ("solimp", (0.99, 0.9, 0.001), "d0 <= dwidth"),
        ("cone", "round", "'elliptic' or 'pyramidal'"),
        ("impratio", 0.5, ">= 1"),
    ],
)
def test_bad_settings_name_the_field_and_the_bound(field, value, bound):
    with pytest.raises(ArgumentError, match=field) as e:
        MujocoSettings(**{field: value})
    assert bound in str(e.value)


def test_settings_round_trip_and_reference():
    """to_dict/from_dict round-trip; unknown keys raise; the reference has a quarter of the step and
    five times the iterations with the same constraint time constants."""
    s = MujocoSettings()
    assert engine_settings(s.to_dict()) == s
    with pytest.raises(UnknownKeyError):
        MujocoSettings.from_dict({"engine": "mujoco", "iterashuns": 3})
    ref = s.reference()
    assert ref.substeps == 4 * s.substeps and ref.iterations == 5 * s.iterations
    assert ref.noslip_iterations == 5 * s.noslip_iterations
    assert (ref.contact_timeconst, ref.limit_timeconst, ref.solimp) == (
        s.contact_timeconst,
        s.limit_timeconst,
        s.solimp,
    )


def test_branched_lifts_equal_whole_trials():
    """run_trials shares the closing and forks the lifts (Linux); a fork copies MuJoCo's whole data,
    warm start included, so each branched result is run_trial's with that seed, bit for bit."""
    from planar_sim.trial import can_branch, run_trials

    if not can_branch():
        pytest.skip("branching needs os.fork")
    branched = run_trials("paper", "box:150x30", seeds=[0, 5], trace=True, engine="mujoco")
    for seed, b in zip((0, 5), branched, strict=True):
        whole = run_trial("paper", "box:150x30", seed=seed, trace=True, engine="mujoco")
        fb, fw = b.fingerprint(), whole.fingerprint()
        assert fb == fw
    assert branched[0].lift_height != branched[1].lift_height
