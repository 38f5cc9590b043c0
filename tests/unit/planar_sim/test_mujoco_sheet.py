"""A flexible sheet in MuJoCo: the same segment chain as Pymunk's, checked against Euler-Bernoulli."""

from __future__ import annotations

import pytest

from planar_sim.objects import cantilever_tip_deflection, parse_object, sheet_chain
from planar_sim.trial import run_trial

mujoco = pytest.importorskip("mujoco")

SHEET = "sheet:150x3@rubber"  # the prototype's sheet (15 segments by default)


def _tip_deflection(obj, tip_load: float, g: float, seconds: float = 2.0) -> float:
    """Settled drop (m) of the right cantilever's tip, the middle segment clamped at its centre."""
    from planar_sim.mujoco_world import clamped_sheet_mjcf

    m = mujoco.MjModel.from_xml_string(clamped_sheet_mjcf(obj, gravity=g))
    d = mujoco.MjData(m)
    ch = sheet_chain(obj)
    tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"seg_r{ch.segments // 2}")
    half = ch.segment_length / 2
    m.dof_damping[:] = m.dof_damping * 100  # settles in a second; damping leaves the statics alone

    def end():
        return d.xpos[tip] + d.xmat[tip].reshape(3, 3)[:, 0] * half

    mujoco.mj_forward(m, d)
    z0 = float(end()[2])
    for _ in range(int(seconds / m.opt.timestep)):
        d.qfrc_applied[:] = 0.0
        if tip_load:
            mujoco.mj_applyFT(m, d, [0.0, 0.0, -tip_load], [0.0, 0.0, 0.0], end(), tip, d.qfrc_applied)
        mujoco.mj_step(m, d)
    mujoco.mj_forward(m, d)
    return z0 - float(end()[2])


@pytest.mark.parametrize(("tip_load", "g"), [(0.0, 0.0981), (0.01, 0.0)])
def test_clamped_sheet_matches_euler_bernoulli(tip_load, g):
    # The loads of the Pymunk test (tests/unit/planar_sim/test_materials_sheets.py): small
    # deflections. The clamp is the middle segment's centre, so each side is a cantilever of L/2
    # (7.5 segments: the chain's own discretisation error is about 1%).
    o = parse_object(SHEET)
    eb = cantilever_tip_deflection(o, o.width / 2, tip_load, g)
    assert _tip_deflection(o, tip_load, g) == pytest.approx(eb, rel=0.05)


def test_a_whole_mujoco_trial_runs_with_a_sheet():
    r = run_trial("paper", SHEET, seed=0, engine="mujoco")
    assert r.engine == "mujoco" and r.outcome != "invalid", r.invalid_reason
    assert r.object["segments"] == 15
    assert r.fingerprint() == run_trial("paper", SHEET, seed=0, engine="mujoco").fingerprint()


def test_mujoco_chain_converges_in_the_segment_count():
    base = parse_object(SHEET)
    errs = []
    for n in (5, 9, 15):
        o = base.with_(segments=n)
        eb = cantilever_tip_deflection(o, o.width / 2, 0.01, 0.0)
        errs.append(abs(_tip_deflection(o, 0.01, 0.0) / eb - 1))
    assert errs == sorted(errs, reverse=True) and errs[-1] < 0.02, errs
