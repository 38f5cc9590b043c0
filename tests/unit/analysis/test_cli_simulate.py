"""End to end: ``crawlergrip simulate``."""

from __future__ import annotations

import json

import pytest

from analysis.cli import main


def test_simulate_json(capsys):
    assert main(["simulate", "--object", "cyl:20", "--seed", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["seed"] == 1 and d["object"]["spec"] == "cyl:20"
    assert d["outcome"] in ("power", "pinch", "ejected", "dropped", "invalid")


def test_simulate_text_and_filmstrip(capsys, tmp_path):
    png = tmp_path / "f.png"
    assert main(["simulate", "--object", "box:50x30", "--filmstrip", str(png)]) == 0
    out = capsys.readouterr().out
    assert "box:50x30" in out and "mode switches" in out
    assert png.stat().st_size > 1000


@pytest.mark.parametrize("argv, words", [
    (["simulate", "--object", "box:50"], "WxT"),
    (["simulate", "--object", "sphere:3"], "box, cyl, poly"),
    (["simulate", "--design", "nonsense"], "paper"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1
