"""The peer scene of bench/bench_peers.py: its controller against the model, its scenes build.

The controller checks need no engine; the scene checks skip where the ``bench`` extra
(pybullet, mujoco) is not installed. No timing is asserted.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

from tendon_model.compiled import scalar_model
from tendon_model.design import GripperDesign

BENCH = Path(__file__).resolve().parents[2] / "bench"
sys.path.insert(0, str(BENCH))

from peers import scene  # noqa: E402


def _bench_peers():
    spec = importlib.util.spec_from_file_location("bench_peers", BENCH / "bench_peers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_scene_uses_the_paper_design():
    d = GripperDesign.paper_optimum()
    assert (scene.R_M, scene.r_M, scene.R_I, scene.r_I) == pytest.approx((d.R_M, d.r_M, d.R_I, d.r_I))
    assert (scene.L_P, scene.L_D, scene.THICK) == pytest.approx((d.l_P, d.l_D, d.link_thickness))
    assert scene.T_MAX == pytest.approx(d.T_max)


@pytest.mark.parametrize("qM, qI", [(0.0, 0.0), (0.3, 0.5), (1.2, 0.9), (1.57, 1.57)])
@pytest.mark.parametrize("T", [0.0, 37.5, 100.0])
def test_tendon_torques_are_eq1_without_crawler(qM, qI, T):
    act = scalar_model(GripperDesign.paper_optimum()).actuation
    # both fingers in the same posture, slider-side tension = motor tension (no crawler)
    tM1, tI1, tM2, tI2, _ = act(qM, qI, qM, qI, T, T)
    aM, aI = scene.tendon_torques(T, qM, qI)
    assert (aM, aI) == pytest.approx((tM1, tI1), rel=1e-12, abs=1e-15)
    assert (aM, aI) == pytest.approx((tM2, tI2), rel=1e-12, abs=1e-15)
    # the closed form, N m
    assert aM == pytest.approx((0.020 * math.sqrt(1 + math.sin(qM)) + 0.019) * T)


def test_joint_torques_add_return_spring_and_damping():
    aM, aI = scene.tendon_torques(80.0, 0.4, 0.2)
    tM, tI = scene.joint_torques(80.0, 0.4, 0.2, 1.0, -2.0)
    assert tM == pytest.approx(aM - 0.1 * (0.4 + math.pi / 6) - 0.005 * 1.0)
    assert tI == pytest.approx(aI - 0.1 * (0.2 + math.pi / 6) + 0.005 * 2.0)


def test_schedule_and_disturbance():
    assert scene.tension(0) == 0.0
    assert scene.tension(500) == pytest.approx(50.0)
    assert scene.tension(6000) == pytest.approx(100.0)
    assert scene.palm_lift(1499) == (0.0, 0.0)
    assert scene.palm_lift(1700) == pytest.approx((0.1, 0.5))
    a, b = scene.Disturbance(3), scene.Disturbance(3)
    assert not a.update(1499, 0.0)
    assert a.update(1700, 0.1) and not a.update(1701, 0.1)
    assert math.hypot(a.fx, a.fz) == pytest.approx(40.0 * 0.1)
    b.update(1700, 0.1)
    assert (a.fx, a.fz) == (b.fx, b.fz)


def test_hold_check():
    h = scene.HoldCheck()
    h.update(1500, 0.0, 0.005)
    h.update(1700, 0.1, 0.09)
    assert h.held
    h.update(1800, 0.15, 0.1)  # lags the palm by 55 mm
    assert not h.held and h.drop_lift == pytest.approx(0.15)


def test_report_ratios():
    bp = _bench_peers()

    def cg(wall):
        return {
            "wall": wall,
            "cpu": wall,
            "steps": 1000,
            "dt": 5e-4,
            "substeps": 2,
            "outcome": "pinch",
            "lift_height": 0.3,
        }

    def peer(wall):
        return {
            "wall": wall,
            "cpu": wall,
            "steps": 6700,
            "dt": 1e-3,
            "held": True,
            "drop_lift": None,
            "build": 0.01,
        }

    runs = {"crawlergrip:box:50x10": [cg(0.1)], "pybullet": [peer(1.0)], "mujoco": [peer(0.2)]}
    info = {k: [{"import": 0.5, "first": 0.3, "runs": v}] for k, v in runs.items()}
    procs = {"simulate": [{"wall": 1.2, "cpu": 1.0}], "mujoco": [{"wall": 0.6, "cpu": 0.5}]}
    meta = dict(date="d", cpu="c", cores="2", load_start="0", load_end="0", versions="v", note="")
    text = bp.report(runs, info, procs, [], meta, rounds=1, trials=1)
    assert "| 10.00x |" in text and "| 2.00x |" in text
    assert "| one trial >= 10x faster than the PyBullet scene | 10.00 | yes | 10.00 | yes |" in text
    assert "| per loop step within 1.5x of the MuJoCo scene | 3.35 | no | 3.35 | no |" in text
    assert (
        "| `crawlergrip simulate` process within 1.5x of the MuJoCo process | 2.00 | no | 2.00 | no |" in text
    )


def test_mujoco_scene_compiles():
    pytest.importorskip("mujoco")
    from peers import mujoco_scene

    sc = mujoco_scene.Scene()
    assert sc.model.nq == 1 + 4 + 7  # lift, four hinges, the box's free joint
    assert sc.model.opt.timestep == pytest.approx(scene.DT)


def test_pybullet_scene_builds():
    pb = pytest.importorskip("pybullet")
    from peers import pybullet_scene

    sc = pybullet_scene.Scene()
    try:
        sc.reset()
        names = [pb.getJointInfo(sc.hand, j, physicsClientId=sc.cid)[1].decode() for j in range(5)]
        assert names == ["lift", "mp1", "ip1", "mp2", "ip2"]
    finally:
        pb.disconnect(sc.cid)


def test_report_engine_share_and_bounds():
    """The engine's share and the no-Python bounds are the ratios of the timed Chipmunk steps."""
    bp = _bench_peers()
    cg = {
        "wall": 0.1,
        "cpu": 0.1,
        "steps": 1000,
        "dt": 5e-4,
        "substeps": 2,
        "outcome": "pinch",
        "lift_height": 0.3,
    }
    peer = {"steps": 6700, "dt": 1e-3, "held": True, "drop_lift": None, "build": 0.01}
    runs = {
        "crawlergrip:box:50x10": [cg],
        "pybullet": [dict(peer, wall=1.0, cpu=1.0)],
        "mujoco": [dict(peer, wall=0.2, cpu=0.2)],
    }
    info = {k: [{"import": 0.5, "first": 0.3, "runs": v}] for k, v in runs.items()}
    calls = {"read": 1e-6, "write": 1e-6, "per_loop_step": 3e-6}
    info["crawlergrip:box:50x10"][0].update(
        engine={"step_s": 0.04, "pymunk_steps": 2000, "steps": 1000, "empty_s": 5e-8}, calls=calls
    )
    meta = dict(date="d", cpu="c", cores="2", load_start="0", load_end="0", versions="v", note="")
    text = bp.report(runs, info, {}, [], meta, rounds=1, trials=1)
    # 40 ms of 100 ms; 20 us per Pymunk step; 60 us of the rest per loop step; 1.0/0.04 and 0.2/0.04;
    # per loop step 40 us against MuJoCo's 0.2 s / 6700.
    assert "| box:50x10 | 40.0 | 40% | 20.0 | 60.0 | 25.00x | 5.00x | 1.34 |" in text
    assert "together **3.0 us per loop step**" in text
    assert (
        "| one trial >= 2.5x faster than the MuJoCo scene | 2.00 | no | 2.00 | no | 2.00 | no | 5.00 | yes |"
        in text
    )


def test_engine_time_counts_every_chipmunk_step_of_a_real_trial():
    import planar_sim.world as world_mod
    from planar_sim.trial import run_trial

    bp = _bench_peers()
    real = world_mod._space_step
    results = []

    def trial():
        r = run_trial("paper", "cyl:80", seed=0)
        results.append(r)
        return r

    e = bp._engine_time(trial)
    assert world_mod._space_step is real  # the handle is put back
    (r,) = results
    assert e["pymunk_steps"] == 2 * r.steps and e["steps"] == r.steps
    assert 0.0 < e["step_s"] < r.wall_time  # part of the trial, not all of it
    costs = bp._call_costs(GripperDesign.paper_optimum(), "cyl:80", n=200)
    assert set(costs) == {"read", "write", "actuation", "passive", "x_t", "belt position", "per_loop_step"}
    assert costs["per_loop_step"] > costs["write"] * 2 > 0.0
