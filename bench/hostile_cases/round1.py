"""The hostile cases of issue 13: design files, objects, optimize arguments, storages, tables, secrets."""

from __future__ import annotations

import json
import math

from .common import (
    TABLE_I_MM,
    Case,
    _batch_table,
    _fifo,
    _journal,
    _journal_reads,
    _mkdir,
    _rows_unchanged,
    _symlink,
    _toml,
    _unchanged,
    _write,
)


def round1_cases() -> list[Case]:
    """The cases of issue 13, in the order of the issue's bullets."""
    table = _toml(TABLE_I_MM)
    angles = [math.pi / 2 + 4 * math.pi * k / 5 for k in range(5)]
    pentagram = "poly:" + ";".join(f"{20 * math.cos(a):.4f},{20 * math.sin(a):.4f}" for a in angles)
    out = []
    g = "design files"
    for name, content, words in [
        ("n.toml", "design = 5\n", ("'design' as a table",)),
        ("l.json", json.dumps({"design": [1, 2]}), ("not a list",)),
        ("s.json", json.dumps({"design": "l_D = 74"}), ("not a string",)),
        ("z.json", json.dumps({"design": None}), ("not null",)),
        ("top.json", "null", ("not null",)),
        ("big.json", json.dumps({**TABLE_I_MM, "l_D": 10**400}), ("fits a float",)),
        ("big.toml", _toml({**TABLE_I_MM, "l_D": 10**400}), ("fits a float",)),
        ("deep.json", "[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
        ("deep.toml", "a = " + "[" * 100_000 + "]" * 100_000, ("nested too deeply",)),
        ("digits.json", '{"l_D": ' + "9" * 5000 + "}", ("JSON",)),
        ("bool.toml", _toml({**TABLE_I_MM, "k_s": "true"}), ("k_s=True", "boolean")),
        ("str.json", json.dumps({**TABLE_I_MM, "l_M": "70"}), ("l_M='70'", "string")),
        ("null.json", json.dumps({**TABLE_I_MM, "l_M": None}), ("l_M=None", "null")),
        ("flag.json", json.dumps({**TABLE_I_MM, "literal_stopper": 1}), ("literal_stopper",)),
        ("utf.json", b"\xff\xfe{}", ("UTF-8",)),
        ("huge.json", b" " * 2_000_000, ("at most 1000000 bytes",)),
        ("nan.json", json.dumps({**TABLE_I_MM, "l_D": float("nan")}), ("finite",)),
        ("bad.toml", "l_D = = 3\n", ("TOML",)),
    ]:
        out.append(
            Case(
                g,
                f"design check {name}",
                ["design", "check", "{d}/" + name],
                words=words,
                setup=_write(name, content),
            )
        )
    out += [
        Case(
            g,
            "design show of a FIFO named x.json",
            ["design", "show", "--design", "{d}/x.json"],
            words=("regular file",),
            setup=_fifo("x.json"),
        ),
        Case(
            g,
            "statics --design /dev/zero as zero.json",
            ["statics", "--design", "{d}/zero.json"],
            words=("regular file",),
            setup=_symlink("zero.json", "/dev/zero"),
        ),
        Case(g, "--design /dev/zero", ["simulate", "--design", "/dev/zero"], words=("suffix",)),
        Case(
            g,
            "a folder named d.toml",
            ["design", "check", "{d}/d.toml"],
            words=("folder",),
            setup=_mkdir("d.toml"),
        ),
        Case(
            g,
            "a valid design file",
            ["design", "check", "{d}/ok.toml"],
            expect="ok",
            setup=_write("ok.toml", table),
        ),
    ]
    g = "objects"
    out += [
        Case(g, "pentagram polygon", ["simulate", "--object", pentagram], words=("cross",)),
        Case(
            g,
            "square wound twice",
            ["simulate", "--object", "poly:0,0;10,0;10,10;0,10;0,0;10,0;10,10;0,10"],
            words=("repeats",),
        ),
        Case(g, "bow tie", ["simulate", "--object", "poly:0,0;10,0;0,10;10,10"], words=("cross",)),
        Case(g, "near-zero area", ["simulate", "--object", "poly:0,0;1,0;1,1"], words=("mm^2",)),
        Case(
            g,
            "box:500x10 wider than the hand",
            ["simulate", "--object", "box:500x10"],
            words=("500 mm wide", "223.3 mm"),
        ),
        Case(
            g,
            "score cyl:300",
            ["score", "--objects", "cyl:300", "--trials", "1", "--workers", "1"],
            words=("300 mm wide",),
        ),
    ]
    g = "optimize arguments and outputs"
    opt = ["optimize", "--study", "o", "--storage", "sqlite:///{d}/o.db", "--trials", "2"]
    ana = [*opt, "--objective", "analytic", "--no-prune"]
    out += [
        Case(g, "--objects cyl:-3", [*opt, "--objects", "cyl:-3"], words=("> 0 mm",), absent=("o.db",)),
        Case(
            g,
            "--objects box:500x10",
            [*opt, "--objects", "box:500x10"],
            words=("search box",),
            absent=("o.db",),
        ),
        Case(
            g,
            "--warm-start outside the box",
            [*ana, "--warm-start", "{d}/ws.json"],
            words=("l_D",),
            absent=("o.db",),
            setup=_write("ws.json", json.dumps([{**TABLE_I_MM, "l_D": 500}])),
        ),
        Case(
            g,
            "--warm-start with a string",
            [*ana, "--warm-start", "{d}/ws.json"],
            words=("string",),
            absent=("o.db",),
            setup=_write("ws.json", json.dumps([{**TABLE_I_MM, "l_D": "74"}])),
        ),
        Case(
            g,
            "--warm-start missing",
            [*ana, "--warm-start", "{d}/none.json"],
            words=("not found",),
            absent=("o.db",),
        ),
        Case(g, "--heartbeat -5", [*opt, "--heartbeat", "-5"], words=("--heartbeat",), absent=("o.db",)),
        Case(
            g, "--stale-after -1", [*opt, "--stale-after", "-1"], words=("--stale-after",), absent=("o.db",)
        ),
        Case(
            g,
            "--analytic-delay nan",
            [*ana, "--analytic-delay", "nan"],
            words=("--analytic-delay",),
            absent=("o.db",),
        ),
        Case(
            g,
            "--workers 24 on this machine",
            [*ana, "--workers", "24"],
            words=("--oversubscribe",),
            absent=("o.db",),
        ),
        Case(g, "--timeout inf", [*ana, "--timeout", "inf"], words=("--timeout",), absent=("o.db",)),
        Case(
            g,
            "study name ../x without a storage",
            ["optimize", "--study", "../x", "--trials", "1"],
            words=("path separators",),
        ),
        Case(g, "a good analytic run", [*ana, "--objects", "box:50x10"], expect="ok"),
        Case(g, "statics --plot x.txt", ["statics", "--plot", "{d}/x.txt"], words=("image format",)),
        Case(
            g,
            "statics --plot in a missing folder",
            ["statics", "--plot", "{d}/no/x.png"],
            words=("does not exist",),
        ),
        Case(g, "sensitivity --plot s.xyz", ["sensitivity", "--plot", "{d}/s.xyz"], words=("image format",)),
        Case(
            g,
            "sensitivity --out s.json",
            ["sensitivity", "--method", "morris", "--target", "score", "--out", "{d}/s.json"],
            words=(".csv",),
        ),
        Case(
            g,
            "study show --plot onto a file",
            ["study", "show", "--study", "o", "--storage", "sqlite:///{d}/o.db", "--plot", "{d}/f"],
            words=("is a file",),
            setup=_write("f", ""),
        ),
        Case(
            g, "simulate --filmstrip x.xyz", ["simulate", "--filmstrip", "{d}/x.xyz"], words=("image format",)
        ),
        Case(
            g,
            "report --out onto a file",
            ["report", "--design", "paper", "--out", "{d}/f"],
            words=("is a file",),
            setup=_write("f", ""),
        ),
        Case(g, "screen --out x.txt", ["screen", "--samples", "8", "--out", "{d}/x.txt"], words=(".csv",)),
    ]
    g = "storages"
    out += [
        Case(
            g,
            "torn journal, resumed",
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                "journal:{d}/t.log",
                "--trials",
                "5",
                "--objective",
                "analytic",
                "--no-prune",
            ],
            expect="ok",
            setup=_journal("t.log", "torn"),
            check=_journal_reads("t.log"),
        ),
        Case(
            g,
            "journal torn then appended to, resumed",
            [
                "optimize",
                "--study",
                "j",
                "--storage",
                "journal:{d}/f.log",
                "--trials",
                "5",
                "--objective",
                "analytic",
                "--no-prune",
            ],
            words=("f.log", "at byte"),
            setup=_journal("f.log", "fused"),
        ),
        Case(
            g,
            "journal torn then appended to, shown",
            ["study", "show", "--study", "j", "--storage", "journal:{d}/f.log", "--no-rescore"],
            words=("f.log", "at byte"),
            setup=_journal("f.log", "fused"),
        ),
        Case(
            g,
            "1-byte file as sqlite:///FILE",
            [*ana[:4], "sqlite:///{d}/one", *ana[5:]],
            words=("not an SQLite database",),
            setup=_write("one", "x"),
            check=_unchanged("one", b"x"),
        ),
        Case(
            g,
            "a folder as sqlite:///DIR",
            [*ana[:4], "sqlite:///{d}/dir", *ana[5:]],
            words=("dir",),
            setup=_mkdir("dir"),
        ),
        Case(
            g,
            "journal in a missing folder",
            [*ana[:4], "journal:{d}/no/j.log", *ana[5:]],
            words=("does not exist",),
        ),
        Case(
            g,
            "study show of a missing database",
            ["study", "show", "--study", "o", "--storage", "sqlite:///{d}/none.db"],
            words=("does not exist",),
        ),
    ]
    g = "resumable tables"
    out += [
        Case(
            g,
            "score table resumed with other settings",
            [
                "sensitivity",
                "--method",
                "morris",
                "--target",
                "score",
                "--samples",
                "2",
                "--trials",
                "1",
                "--workers",
                "1",
                "--out",
                "{d}/m.csv",
                "--no-progress",
            ],
            words=("other settings", "trials 2 -> 1"),
            setup=_batch_table("m.csv"),
            check=_rows_unchanged("m.csv"),
        ),
    ]
    g = "secrets"
    out += [
        Case(
            g,
            "?password= in a sqlite URL",
            [*ana[:4], "sqlite:///{d}/p.db?password=hunter2", *ana[5:]],
            expect="ok",
            secrets=("hunter2",),
        ),
        Case(
            g,
            "password with @ on a server that is down",
            [*ana[:4], "postgresql://crawler:p@ss@127.0.0.1:9/x", *ana[5:]],
            secrets=("p@ss", "ss@"),
        ),
        Case(
            g,
            "?password= on a server that is down",
            [*ana[:4], "postgresql://crawler@127.0.0.1:9/x?password=hunter2", *ana[5:]],
            secrets=("hunter2",),
        ),
        Case(
            g,
            "unknown driver with a password",
            ["study", "show", "--study", "o", "--storage", "nosuchdb://u:hunter2@localhost/x"],
            secrets=("hunter2",),
        ),
        Case(
            g,
            "report of a study on a server that is down",
            [
                "report",
                "--design",
                "best",
                "--study",
                "o",
                "--storage",
                "postgresql://u:hunter2@127.0.0.1:9/x",
                "--out",
                "{d}/r",
            ],
            secrets=("hunter2",),
        ),
        Case(
            g, "a storage that is not understood", [*ana[:4], "u:hunter2@db", *ana[5:]], secrets=("hunter2",)
        ),
    ]
    return out
