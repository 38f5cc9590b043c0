"""Every command in the README runs as written (issue 26), and its numbers are the commands' numbers.

A "command" is a line of an indented code block that starts with ``crawlergrip`` (or the
``crawlergrip`` part of a ``... && ...`` line), and every fenced ``python`` block. The fast tests
check that each command parses with the real argument parser and each Python block compiles, and
that CI runs the README's test command; the slow ones run them all, in order, in a fresh folder
holding a copy of ``examples/`` and ``studies/`` (what a user's checkout has), and compare the
paper design's table with a fresh score in each engine. The ``pip install`` steps of the first two
commands are what ``.ci/run`` itself does in a fresh venv.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def indented_blocks(text: str) -> list[str]:
    """The README's indented (4-space) code blocks outside fenced blocks, each as one string."""
    blocks, cur, fenced, prev_blank = [], [], False, True
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        if line.startswith("    ") and (cur or prev_blank):
            cur.append(line[4:])
        elif cur and not line.strip():
            cur.append("")
        else:
            if cur:
                blocks.append("\n".join(cur).strip("\n"))
                cur = []
        prev_blank = not line.strip()
    if cur:
        blocks.append("\n".join(cur).strip("\n"))
    return blocks


def python_blocks(text: str) -> list[str]:
    """The README's fenced ``python`` blocks."""
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def commands(text: str) -> list[list[str]]:
    """Every ``crawlergrip`` command of the indented blocks, as argv lists (comments dropped)."""
    out = []
    for block in indented_blocks(text):
        for line in block.replace("\\\n", " ").splitlines():
            for part in line.split("&&"):
                if part.split()[:1] == ["crawlergrip"]:
                    out.append(shlex.split(part, comments=True))
    return out


CMDS = commands(README)


def _id(argv: list[str]) -> str:
    return " ".join(argv[1:4])


def test_the_readme_has_the_commands_this_test_knows_of():
    # the parse is not vacuous: the first command's main job, the tour, a study, the summary
    joined = [" ".join(c) for c in CMDS]
    assert "crawlergrip report --design paper --out report/" in joined
    assert any(c[1:3] == ["study", "show"] for c in CMDS) and any(c[1] == "optimize" for c in CMDS)
    assert len(CMDS) >= 15 and len(python_blocks(README)) >= 2


@pytest.mark.parametrize("argv", CMDS, ids=_id)
def test_every_readme_command_parses(argv):
    from analysis.cli import build_parser

    args = build_parser().parse_args(argv[1:])  # an unknown flag or choice exits here
    assert callable(args.func)


@pytest.mark.parametrize("i", range(len(python_blocks(README))))
def test_every_readme_python_block_compiles(i):
    compile(python_blocks(README)[i], f"README python block {i}", "exec")


def test_ci_runs_the_readme_test_command():
    test_cmd = next(c for b in indented_blocks(README) for c in b.splitlines() if "python -m pytest" in c)
    pytest_part = test_cmd[test_cmd.index("python -m pytest") :]
    assert pytest_part in (ROOT / ".ci" / "run").read_text()


def _crawlergrip() -> list[str]:
    exe = Path(sys.executable).with_name("crawlergrip")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "analysis.cli"]


@pytest.fixture(scope="module")
def checkout(tmp_path_factory):
    d = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "examples", d / "examples")
    shutil.copytree(
        ROOT / "studies", d / "studies", ignore=shutil.ignore_patterns("*.journal", "__pycache__")
    )
    return d


def _env() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


@pytest.mark.slow
def test_every_readme_command_runs_as_written(checkout):
    pytest.importorskip("mujoco")  # the first command installs the [mujoco] extra
    for argv in CMDS:  # in README order: later commands use what earlier ones wrote
        r = subprocess.run(
            _crawlergrip() + argv[1:], cwd=checkout, env=_env(), capture_output=True, text=True, timeout=600
        )
        assert r.returncode == 0, f"{' '.join(argv)} exited {r.returncode}: {r.stderr.strip()[-800:]}"
        for flag in ("--out", "--filmstrip", "--gif", "--plot"):
            if flag in argv:
                assert (checkout / argv[argv.index(flag) + 1]).exists(), f"{' '.join(argv)}: no {flag} output"


@pytest.mark.slow
def test_the_readme_python_blocks_run_as_one_script(checkout):
    pytest.importorskip("mujoco")
    script = checkout / "readme_tour.py"
    script.write_text("\n".join(python_blocks(README)))
    r = subprocess.run(
        [sys.executable, str(script)], cwd=checkout, env=_env(), capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr[-1500:]
    assert (checkout / "report_api" / "report.html").exists()


def _readme_table() -> dict[str, tuple[int, str, int, str]]:
    sec = README[README.index("**Simulated trials**") :]
    rows = re.findall(r"^\| (box:\S+|cyl:\S+) \| (\d+) \| ([^|]+) \| (\d+) \| ([^|]+) \|$", sec, flags=re.M)
    return {o: (int(a), b.strip(), int(c), d.strip()) for o, a, b, c, d in rows}


def _outcome_text(outcomes: list[str]) -> str:
    return ", ".join(f"{k} x{n}" for k, n in Counter(outcomes).items())


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pymunk", "mujoco"])
def test_the_readme_table_of_the_paper_design_is_what_score_prints(engine, checkout):
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    table = _readme_table()
    assert len(table) == 7
    cmd = ["score", "--design", "paper", "--trials", "4", "--seed", "0", "--json", "--engine", engine]
    r = subprocess.run(
        _crawlergrip() + cmd, cwd=checkout, env=_env(), capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    col = 0 if engine == "pymunk" else 2
    for o in d["objects"]:
        lift, outcomes = table[o["object"]][col : col + 2]
        assert lift == round(1000 * o["mean_lift_height"]), o["object"]
        assert outcomes == _outcome_text(o["outcomes"]), o["object"]
    score = re.search(r"Score \(eq\. 11\) ([\d.]+) in Pymunk, ([\d.]+) in MuJoCo", README)
    assert score is not None
    assert float(score.group(1 if engine == "pymunk" else 2)) == round(d["score"], 2)
