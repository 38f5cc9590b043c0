"""The product's layout (issue 26, item 3): no import circles, no module over 600 lines.

"Product" is every Python module of ``tendon_model``, ``planar_sim``, ``analysis`` and ``bench``.
An import counts wherever it is written (module level or inside a function: a lazy import that
closes a circle is still a circle), except under ``if TYPE_CHECKING:``, which never runs. The
checker is tried on small made-up packages first, so that it is known to find what it looks for.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("tendon_model", "planar_sim", "analysis", "bench")
MAX_LINES = 600


def modules(root: Path, packages: tuple[str, ...]) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under the packages (a package is its ``__init__``).

    Scripts in ``bench/`` import each other by their bare names (``from bench_engines import ...``,
    with ``bench/`` on ``sys.path``), so each is known by its bare name too.
    """
    out: dict[str, Path] = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = list(f.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
            if pkg == "bench" and len(parts) == 2:
                out.setdefault(parts[1], f)
    return out


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                skip.update(id(n) for n in ast.walk(sub))
    return skip


def import_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the product modules it imports (``from pkg import name``: ``pkg.name`` if a module)."""
    by_file: dict[Path, str] = {}
    for name, f in mods.items():
        by_file.setdefault(f, name)  # the dotted name first (sorted insertion above)

    def resolve(name: str) -> str | None:
        while name:
            if name in mods:
                return by_file[mods[name]]
            name = name.rpartition(".")[0]
        return None

    graph: dict[str, set[str]] = {}
    for f, me in by_file.items():
        tree = ast.parse(f.read_text(), filename=str(f))
        skip = _type_checking_nodes(tree)
        package = me if f.name == "__init__.py" else me.rpartition(".")[0]
        targets: set[str] = set()
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    full = ".".join(base + ([node.module] if node.module else []))
                else:
                    full = node.module or ""
                names = [f"{full}.{a.name}" if f"{full}.{a.name}" in mods else full for a in node.names]
            else:
                continue
            for n in names:
                t = resolve(n)
                if t is not None and t != me:
                    targets.add(t)
        graph[me] = targets
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def test_the_checker_finds_direct_lazy_and_longer_circles(tmp_path):
    _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/a.py": "from . import b\n",
            "pkg/b.py": "def f():\n    from pkg.a import x\n",  # lazy, still a circle
            "pkg/c.py": "import pkg.d\n",
            "pkg/d.py": "from .e import y\n",
            "pkg/e.py": "from pkg import c\n",  # c -> d -> e -> c
            "pkg/f.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import g\n",
            "pkg/g.py": "from pkg.f import z\n",  # f's import never runs: no circle
            "pkg/sub/__init__.py": "from .h import k\n",
            "pkg/sub/h.py": "from ..a import q\n",
        },
    )
    graph = import_graph(modules(tmp_path, ("pkg",)))
    assert graph["pkg.sub.h"] == {"pkg.a"} and graph["pkg.sub"] == {"pkg.sub.h"}
    assert circles(graph) == [["pkg.a", "pkg.b"], ["pkg.c", "pkg.d", "pkg.e"]]


def test_no_product_module_imports_one_that_imports_it_back():
    found = circles(import_graph(modules(ROOT, PACKAGES)))
    assert found == [], "import circles (each a set of modules that import each other): " + "; ".join(
        " <-> ".join(c) for c in found
    )


@pytest.mark.parametrize("package", PACKAGES)
def test_no_product_module_is_over_600_lines(package):
    long = {
        str(f.relative_to(ROOT)): n
        for f in sorted((ROOT / package).rglob("*.py"))
        if (n := len(f.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}, f"modules over {MAX_LINES} lines (split them by topic): {long}"


def test_the_size_check_sees_every_module():
    found = modules(ROOT, PACKAGES)
    for must in (
        "tendon_model.design",
        "planar_sim.trial",
        "analysis.cli",
        "bench.bench_peers",
        "bench_peers",
    ):
        assert must in found or any(k.startswith(must + ".") for k in found), must
