"""A hostile case and its outcome, the setups and checks the cases share, and how a case's command runs.

Paths are the case's scratch folder ``d``; ``TIMEOUT_S`` is s, ``MEMORY_LIMIT``
bytes of address space per command, ``TABLE_I_MM`` the paper's Table I in the
mm convention (lengths mm, ``k_s`` N/mm, ``T_pt`` N).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
TIMEOUT_S = 60.0
MEMORY_LIMIT = 6 << 30  # bytes of address space per command
TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


@dataclass
class Case:
    """One hostile input: a command (``{d}`` is the scratch folder), what must happen, and how to prepare."""

    group: str
    name: str
    argv: list[str]
    expect: str = "error"  # "error": exit 2 with one line; "ok": exit 0
    words: tuple[str, ...] = ()  # must appear in the error line
    secrets: tuple[str, ...] = ()  # must appear nowhere in the output
    absent: tuple[str, ...] = ()  # files (under {d}) that must not exist afterwards
    setup: Callable[[Path, Callable[..., subprocess.CompletedProcess]], None] | None = None
    check: Callable[[Path], str | None] | None = None  # returns what is wrong, or None
    python: str | None = None  # run ``python -c python ARGV`` instead of ``python -m analysis ARGV``
    env: dict[str, str] | None = None  # added to the environment ({d}: the scratch folder)
    says: tuple[str, ...] = ()  # must appear in the output of an ok case
    file_limit: int | None = None  # RLIMIT_FSIZE of the command, bytes


@dataclass
class Outcome:
    case: Case
    kind: str  # clean, traceback, hang, wrong
    seconds: float
    detail: str = ""
    extra: dict = field(default_factory=dict)


def _toml(d: dict) -> str:
    return "\n".join(f"{k} = {v}" for k, v in d.items()) + "\n"


def _write(name: str, content: str | bytes) -> Callable:
    def setup(d: Path, run) -> None:
        p = d / name
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content)

    return setup


def _fifo(name: str) -> Callable:
    return lambda d, run: os.mkfifo(d / name)


def _symlink(name: str, target: str) -> Callable:
    return lambda d, run: (d / name).symlink_to(target)


def _mkdir(name: str) -> Callable:
    return lambda d, run: (d / name).mkdir()


def _journal(name: str, damage: str) -> Callable:
    """A 3-trial journal study 'j'; its last record torn (``torn``), or torn and appended to (``fused``)."""

    def setup(d: Path, run) -> None:
        r = run(
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                f"journal:{d / name}",
                "--trials",
                "3",
                "--objective",
                "analytic",
                "--no-prune",
            ]
        )
        if r.returncode != 0:
            raise RuntimeError(f"setup failed: {r.stderr}")
        p = d / name
        lines = p.read_bytes().splitlines(keepends=True)
        if damage == "torn":
            lines[-1] = lines[-1][: len(lines[-1]) // 2]
        else:
            lines[-2] = lines[-2][: len(lines[-2]) // 2] + lines[-1]
            del lines[-1]
        p.write_bytes(b"".join(lines))

    return setup


def _journal_reads(name: str) -> Callable:
    def check(d: Path) -> str | None:
        r = subprocess.run(
            [
                sys.executable,
                "-c",
                "import sys; from analysis.study import open_study; "
                f"print(len(open_study('j', 'journal:{d / name}').get_trials()))",
            ],
            capture_output=True,
            text=True,
            env=_env(_repo[0]),
            cwd=d,
            timeout=TIMEOUT_S,
        )
        return None if r.returncode == 0 else f"journal unreadable afterwards: {r.stderr.strip()[-200:]}"

    return check


def _unchanged(name: str, content: bytes) -> Callable:
    return lambda d: None if (d / name).read_bytes() == content else f"{name} was modified"


def _batch_table(name: str) -> Callable:
    """A resumable score table written with trials=2 (two rows, toy trials), to be resumed with --trials 1."""

    def setup(d: Path, run) -> None:
        code = (
            "import numpy as np\n"
            "from analysis.batch import evaluate_batch\n"
            "from analysis.scoring import ScoreFunction\n"
            "from tendon_model.design import DESIGN_SPACE\n"
            "from types import SimpleNamespace as NS\n"
            "def toy(design, obj, protocol=None, seed=0):\n"
            "    return NS(lift_height=design.l_D, outcome='pinch', invalid_reason=None)\n"
            "f = ScoreFunction(trials=2, seed=0, invalid='valid_trials', trial_fn=toy)\n"
            "X = DESIGN_SPACE.sample(2, seed=0)\n"
            f"evaluate_batch(f, X, workers=1, out={str(d / name)!r}, progress=False)\n"
        )
        r = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=_env(_repo[0]), cwd=d
        )
        if r.returncode != 0 or not (d / name).exists():
            raise RuntimeError(f"setup failed: {r.stderr[-300:]}")

    return setup


def _rows_unchanged(name: str) -> Callable:
    def check(d: Path) -> str | None:
        n = len((d / name).read_text().splitlines())
        return None if n == 3 else f"{name} has {n - 1} rows after the refused resume (2 before)"

    return check


_repo = [REPO]


def _env(repo: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env["PYTHONPATH"] = str(repo)
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    return env


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def _runner(repo: Path, cwd: Path, case: Case | None = None) -> Callable[..., subprocess.CompletedProcess]:
    env = _env(repo)
    if case is not None and case.env:
        env.update({k: v.replace("{d}", str(cwd)) for k, v in case.env.items()})
    head = [sys.executable, "-m", "analysis"]
    if case is not None and case.python is not None:
        head = [sys.executable, "-c", case.python]
    fsize = None if case is None else case.file_limit

    def limits() -> None:
        _limit()
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    def run(argv: list[str], timeout: float = TIMEOUT_S, main: bool = False) -> subprocess.CompletedProcess:
        return subprocess.run(
            [*(head if main else [sys.executable, "-m", "analysis"]), *argv],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
            preexec_fn=limits if main else _limit,
            stdin=subprocess.DEVNULL,
        )

    return run
