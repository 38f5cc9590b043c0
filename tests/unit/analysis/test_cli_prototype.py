"""``--objects prototype`` through the command line: the paper's outcome beside the simulated one."""

from __future__ import annotations

import json
import subprocess
import sys

from planar_sim.objects import PROTOTYPE_EXPERIMENTS


def _cli(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "analysis", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**__import__("os").environ, "CRAWLERGRIP_NO_PROGRESS": "1"},
        timeout=600,
    )


def test_score_objects_prototype_prints_each_experiment_beside_the_paper(tmp_path):
    p = _cli("score", "--design", "paper", "--objects", "prototype", "--trials", "1", "--workers", "1",
             "--quiet", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert "paper" in lines[1] and "simulated outcomes" in lines[1]
    for e in PROTOTYPE_EXPERIMENTS:
        row = next(line for line in lines if line.startswith(e.name))
        cols = row.split()
        assert cols[1] == e.spec and cols[2] == e.paper_outcome
        assert cols[-1] in ("pinch", "power", "dropped", "ejected", "invalid")


def test_score_json_records_the_materials(tmp_path):
    out = tmp_path / "s.json"
    p = _cli("score", "--design", "paper", "--objects", "prototype,box:50x10", "--trials", "1", "--workers",
             "1", "--json", "--out", str(out), "--quiet", cwd=tmp_path)  # fmt: skip
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    names = [o["object"] for o in d["objects"]]
    assert names == [e.spec for e in PROTOTYPE_EXPERIMENTS] + ["box:50x10"]
    assert json.loads(out.read_text())["objects"][0]["object"] == "sheet:150x3@rubber"


def test_unknown_set_or_material_is_one_line(tmp_path):
    p = _cli("score", "--design", "paper", "--objects", "box:100x3@stell", "--trials", "1", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "did you mean steel?" in p.stderr
