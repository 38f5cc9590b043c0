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
    assert "box:50x30" in out and "slider modes first reached" in out
    assert png.stat().st_size > 1000


@pytest.mark.parametrize(
    "argv, words",
    [
        (["simulate", "--object", "box:50"], "WxT"),
        (["simulate", "--object", "sphere:3"], "box, cyl, poly"),
        (["simulate", "--design", "nonsense"], "paper"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1


# -- review fixes: seed, output paths checked first, the animation file asked for --------------------


@pytest.fixture
def no_trial(monkeypatch):
    """Fail the test if a trial is simulated (the command must refuse before computing)."""
    import planar_sim.trial

    monkeypatch.setattr(planar_sim.trial, "run_trial", lambda *a, **k: pytest.fail("a trial was simulated"))


def _one_line(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("crawlergrip: error:")
    for w in words:
        assert w in err


def test_negative_seed_names_the_field(capsys):
    _one_line(capsys, ["simulate", "--seed", "-1"], "seed=-1", "seed >= 0")


@pytest.mark.parametrize(
    "flag, name, words",
    [
        ("--filmstrip", "missing/f.png", ["--filmstrip", "does not exist"]),
        ("--gif", "missing/a.gif", ["--gif", "does not exist"]),
        ("--out", "missing/r.json", ["--out", "does not exist"]),
        ("--out", ".", ["--out", "is a folder"]),
        ("--filmstrip", "f.xyz", ["--filmstrip", "unknown image format"]),
        ("--gif", "a.avi", ["--gif", ".gif or .mp4"]),
    ],
)
def test_outputs_checked_before_the_trial(flag, name, words, tmp_path, capsys, no_trial):
    _one_line(capsys, ["simulate", flag, str(tmp_path / name)], *words)


def test_mp4_without_ffmpeg_is_refused_not_renamed(tmp_path, capsys, monkeypatch, no_trial):
    import shutil

    monkeypatch.setattr(shutil, "which", lambda name: None)
    _one_line(capsys, ["simulate", "--gif", str(tmp_path / "a.mp4")], "MP4 needs ffmpeg")
    assert list(tmp_path.iterdir()) == []  # and no a.gif in its place


def test_out_writes_the_json_result(tmp_path, capsys, monkeypatch):
    from planar_sim.protocol import TrialProtocol
    from planar_sim.trial import run_trial

    short = TrialProtocol(ramp_time=0.05, hold_max=0.0, lift=False)
    monkeypatch.setattr(
        "planar_sim.trial.run_trial",
        lambda d, o, seed=0, trace=False: run_trial(d, o, short, seed=seed, trace=trace),
    )
    out = tmp_path / "r.json"
    assert main(["simulate", "--object", "cyl:20", "--seed", "2", "--out", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["seed"] == 2 and d["object"]["spec"] == "cyl:20" and d["dt"] == short.dt
