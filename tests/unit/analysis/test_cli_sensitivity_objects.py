"""`crawlergrip sensitivity --target score --objects LIST`: the score target on chosen objects, like score."""

from __future__ import annotations

import json

import pytest

from analysis.cli import main


def _err(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


def test_the_score_target_runs_on_the_objects_given(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["sensitivity", "--method", "morris", "--target", "score", "--samples", "2", "--trials", "1"]
    assert main([*argv, "--objects", "box:50x30", "--workers", "1", "--json", "-q"]) == 0
    d = json.loads(capsys.readouterr().out)
    # every elementary effect was scored on the one object named (1 trial each)
    text = json.dumps(d)
    assert "box:50x30" in text and "cyl:80" not in text and "box:150x10" not in text


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--method", "sobol", "--objects", "cyl:20"], ("--objects cyl:20", "--target score")),
        (
            ["--method", "morris", "--target", "score", "--objects", "nothing:1"],
            ("unknown object kind 'nothing'",),
        ),
        (["--method", "morris", "--target", "score", "--objects", ","], ("--objects", "at least one object")),
    ],
)
def test_bad_objects_are_one_line(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["sensitivity", *argv]) == 2
    (line,) = _err(capsys)
    for w in words:
        assert w in line
