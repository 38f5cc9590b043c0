"""``--engine`` on simulate/score and ``crawlergrip export``: the second engine through the CLI."""

from __future__ import annotations

import json
import math

import pytest

from analysis.cli import main

mujoco = pytest.importorskip("mujoco")


def _one_line_error(capsys, argv, *needles):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("crawlergrip: error:"), err
    for n in needles:
        assert n in err[0]


def test_simulate_with_mujoco_records_the_engine(capsys):
    assert (
        main(["simulate", "--design", "paper", "--object", "box:150x30", "--engine", "mujoco", "--json"]) == 0
    )
    r = json.loads(capsys.readouterr().out)
    assert r["engine"] == "mujoco"
    assert r["engine_settings"]["engine"] == "mujoco" and r["engine_settings"]["substeps"] >= 1
    assert "mujoco" in r["versions"]
    assert r["outcome"] in ("power", "pinch", "ejected", "dropped", "invalid")
    assert r["steps"] > 1000  # a whole trial was simulated (ramp alone is 2000 steps)


def test_score_with_mujoco_gives_a_score_of_that_engine(capsys):
    argv = ["score", "--design", "paper", "--objects", "box:150x30", "--trials", "2", "--workers", "1", "-q"]
    assert main([*argv, "--engine", "mujoco", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["engine"] == "mujoco" and len(s["objects"][0]["lift_heights"]) == 2
    assert main([*argv, "--json"]) == 0
    p = json.loads(capsys.readouterr().out)
    assert p["engine"] == "pymunk" and p["engine_settings"] == {}
    # The same seeds in both engines (the disturbance draws come from them).
    assert s["objects"][0]["seeds"] == p["objects"][0]["seeds"]


def test_unknown_engine_is_one_line(capsys):
    _one_line_error(capsys, ["simulate", "--engine", "bullet"], "unknown engine 'bullet'", "pymunk", "mujoco")
    _one_line_error(capsys, ["score", "--engine", "", "--trials", "1"], "unknown engine")


def test_export_writes_mjcf_that_loads_and_simulates(tmp_path, capsys):
    out = tmp_path / "hand.xml"
    assert (
        main(["export", "--design", "paper", "--format", "mjcf", "--out", str(out), "--object", "cyl:80"])
        == 0
    )
    m = mujoco.MjModel.from_xml_path(str(out))
    d = mujoco.MjData(m)
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)}
    assert {"palm_z", "MP1", "IP1", "MP2", "IP2", "belt", "obj_x", "obj_z", "obj_rot"} <= names
    assert m.nu == 6  # a motor on each finger joint, the belt and the palm
    mujoco.mj_forward(m, d)
    z0 = float(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")][2])
    for _ in range(400):  # 0.2 s: the cylinder stays on the ground, the hand falls open onto its stops
        mujoco.mj_step(m, d)
    z = float(d.xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")][2])
    assert z0 == pytest.approx(0.040, abs=1e-9)  # resting on the ground: its radius up
    assert abs(z - z0) < 1e-3 and all(map(math.isfinite, d.qpos))
    assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
    # The hand alone, without an object.
    alone = tmp_path / "alone.xml"
    assert main(["export", "--out", str(alone)]) == 0
    m2 = mujoco.MjModel.from_xml_path(str(alone))
    assert mujoco.mj_name2id(m2, mujoco.mjtObj.mjOBJ_BODY, "object") == -1


def test_export_refuses_bad_format_and_suffix(tmp_path, capsys):
    _one_line_error(capsys, ["export", "--format", "urdf", "--out", str(tmp_path / "h.xml")], "export format")
    _one_line_error(capsys, ["export", "--out", str(tmp_path / "h.txt")], "--out", ".xml")
    _one_line_error(capsys, ["export", "--out", str(tmp_path / "no" / "h.xml")], "--out")
    assert not (tmp_path / "h.txt").exists()
