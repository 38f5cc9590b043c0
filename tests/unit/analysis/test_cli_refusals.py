"""Refusals of issue 27 through the command line (items 3, 5, 7, 8, 13): one line, early, named."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest

from analysis._procs import MAX_WORKERS_PER_CORE, max_workers
from analysis._util import check_workers
from analysis.cli import main, resolve_workers
from tendon_model.design import GripperDesign
from tendon_model.errors import ArgumentError

REPO = Path(__file__).resolve().parents[3]
TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


def _err(capsys) -> list[str]:
    return [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]


# item 3: a bound on workers everywhere


def test_workers_are_bounded_with_the_reason():
    assert check_workers(max_workers()) == max_workers()
    with pytest.raises(
        ArgumentError, match=rf"workers=.* must be <= {max_workers()} \({MAX_WORKERS_PER_CORE} per core"
    ):
        check_workers(max_workers() + 1)


@pytest.mark.parametrize(
    "argv",
    [
        ["score", "--trials", "1", "--workers", "1000000"],
        ["screen", "--samples", "8", "--workers", "1000000"],
        ["sensitivity", "--method", "morris", "--target", "score", "--workers", "1000000"],
        [
            "optimize",
            "--study",
            "w",
            "--storage",
            "sqlite:///w.db",
            "--trials",
            "2",
            "--workers",
            "1000000",
            "--oversubscribe",
        ],
    ],
    ids=["score", "screen", "sensitivity", "optimize"],
)
def test_a_million_workers_are_refused_before_any_work(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    (line,) = _err(capsys)
    assert "--workers=1000000" in line or "workers=1000000" in line
    assert "per core" in line
    assert list(tmp_path.iterdir()) == []


def test_no_more_workers_than_tasks():
    assert resolve_workers(4, tasks=1) == 1
    assert resolve_workers(None, tasks=1) == 1


# item 5: --out onto the command's own input


@pytest.fixture
def design_files(tmp_path):
    d = GripperDesign.from_mm(**TABLE_I_MM)
    for name in ("d.json", "d.toml"):
        d.save(tmp_path / name)
    (tmp_path / "m.csv").write_text("width [mm],T_m [N],grasp_force [N]\n10,100,21\n20,100,21\n30,100,21\n")
    return tmp_path


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["simulate", "--design", "{d}/d.json", "--out", "{d}/d.json"], "--design"),
        (["simulate", "--design", "{d}/d.json", "--filmstrip", "{d}/d.json"], "--design"),
        (["score", "--design", "{d}/d.toml", "--trials", "1", "--out", "{d}/d.toml"], "--design"),
        (
            ["calibrate", "--design", "{d}/d.toml", "--measurements", "{d}/m.csv", "--out", "{d}/d.toml"],
            "--design",
        ),
        (
            ["calibrate", "--design", "{d}/d.toml", "--measurements", "{d}/m.csv", "--out", "{d}/./d.json"],
            None,
        ),
    ],
)
def test_an_output_onto_an_input_is_refused_and_the_input_kept(design_files, capsys, argv, flag):
    d = design_files
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    argv = [a.replace("{d}", str(d)) for a in argv]
    code = main(argv)
    lines = _err(capsys)
    if flag is None:  # another file: fine (d.json is not an input of this command)
        assert code == 0
        return
    assert code == 2
    assert (
        len(lines) == 1 and f"is the file given as {flag}" in lines[0] and "overwrite the input" in lines[0]
    )
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before


def test_calibrate_out_with_a_wrong_suffix_is_refused_before_the_fit(design_files, capsys, monkeypatch):
    import analysis.calibrate as cal

    monkeypatch.setattr(cal, "calibrate", lambda *a, **k: pytest.fail("the fit ran"))
    d = design_files
    assert (
        main(
            [
                "calibrate",
                "--design",
                str(d / "d.toml"),
                "--measurements",
                str(d / "m.csv"),
                "--out",
                str(d / "x.txt"),
            ]
        )
        == 2
    )
    (line,) = _err(capsys)
    assert line.startswith("crawlergrip: error: --out ") and ".toml, .json" in line


# item 7: in-memory SQLite


@pytest.mark.parametrize("storage", ["sqlite:///:memory:", "sqlite://"])
def test_an_in_memory_sqlite_url_is_refused(tmp_path, monkeypatch, capsys, storage):
    monkeypatch.chdir(tmp_path)
    argv = ["optimize", "--study", "m", "--storage", storage, "--trials", "2", "--objective", "analytic"]
    assert main([*argv, "--no-prune", "-q", "--workers", "1"]) == 2
    (line,) = _err(capsys)
    assert "in-memory SQLite database" in line and "':memory:'" in line


# item 8: sizes that would not fit in memory


@pytest.mark.parametrize(
    "argv, words",
    [
        (["screen", "--samples", "1000000000000"], ("--samples=1000000000000", "TB of memory")),
        (
            ["sensitivity", "--method", "sobol", "--samples", "1000000000"],
            ("--samples=1000000000", "TB of memory"),
        ),
        (["study", "show", "--study", "x", "--n-boot", "1000000000"], ("--n-boot=1000000000", "[0, 10000]")),
        (["sensitivity", "--method", "morris", "--target", "score", "--trials", "0"], ("--trials=0",)),
    ],
)
def test_oversized_sizes_are_refused_with_the_number(tmp_path, monkeypatch, capsys, argv, words):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    (line,) = _err(capsys)
    for w in words:
        assert w in line


# item 13: messages


def test_a_newline_in_a_path_is_shown_not_cut(tmp_path, capsys):
    assert main(["design", "check", f"{tmp_path}/a\nb.toml"]) == 2
    (line,) = _err(capsys)
    assert line.endswith("a\\nb.toml")


def test_an_emoji_file_name_under_an_ascii_terminal(tmp_path):
    p = tmp_path / "\U0001f600.toml"
    GripperDesign.from_mm(**TABLE_I_MM).save(p)
    r = subprocess.run(
        [sys.executable, "-m", "analysis", "design", "check", str(p)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO), "PYTHONIOENCODING": "ascii"},
    )
    assert r.returncode == 0, r.stderr
    assert "\\U0001f600.toml is a valid design" in r.stdout


def test_a_write_error_names_the_file(tmp_path):
    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200, 200))

    out = tmp_path / "r.json"
    code = f"from tendon_model.io import atomic_write_text; atomic_write_text({str(out)!r}, 'x' * 10000)"
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        preexec_fn=small_files,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert r.returncode == 1
    assert f"OSError: [Errno 27] File too large: '{out}'" in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []  # no temporary file left


def test_filmstrip_suffix_in_capitals_is_accepted(tmp_path, monkeypatch):
    from analysis.cli import simulate_cmd

    args = type(
        "A", (), {"out": None, "filmstrip": str(tmp_path / "x.PNG"), "gif": None, "design": "paper"}
    )()
    simulate_cmd.check_outputs(args)  # no error
