"""One design's model as plain-``math`` functions for a simulator's step loop, without sympy at run time.

:func:`scalar_model` gives the simulator eq. 1 (with capstan friction when the
design has any), the passive joint torques, the tendon-end displacement and the
slider law of one design as plain Python functions of floats. Their code is
generated from the symbolic source (:mod:`tendon_model.symbolic`, by
:func:`tendon_model.scalar_codegen.math_template_source`) once per model variant and
kept in a disk cache, so a process that only simulates never imports sympy and
never re-derives the model: the first process on a machine pays about a second
of derivation, every later one reads a small file.

The cache lives in ``$CRAWLERGRIP_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/crawlergrip`` (default ``~/.cache/crawlergrip``). An entry is
keyed by a hash of the model's source files and the sympy and Python
versions, so a change of the derivation never reads stale code. It holds
Python source that this package generated; the cache is as trusted as the
package's own ``__pycache__``. If it cannot be read or written the code is
generated in memory, as before, with no error. Cached and freshly generated
code are the same text, so results are identical bit for bit.
"""

from __future__ import annotations

import ast
import builtins
import copy
import hashlib
import importlib.metadata
import json
import math
import os
import sys
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from .design import GripperDesign
from .errors import CrawlergripError
from .friction import V_EPS, W_EPS  # the simulator's friction smoothing, importable from here as before

__all__ = ["ScalarModel", "scalar_model", "StepModel", "step_model", "cache_dir", "V_EPS", "W_EPS"]

#: The functions of a scalar model, by template name.
TEMPLATES = ("actuation", "passive", "x_t", "slider", "actuation_friction", "x_offset")

_FLAGS = ("literal_mp_spring", "literal_stopper")
_PARAM_NAMES = tuple(f.name for f in fields(GripperDesign) if f.name not in _FLAGS)
#: The files (or packages: every ``.py`` in them) whose text the generated code depends on.
_SOURCES = ("symbolic", "scalar_codegen.py", "friction.py", "slider.py", "scalar.py", "design")


@dataclass(frozen=True)
class ScalarModel:
    """One design's model as plain-``math`` callables, for a simulator's step loop.

    Attributes
    ----------
    design : GripperDesign
        The design the values were taken from.
    x_ofs : float
        Slider offset ``-r_I*theta_ofs``, m.
    r_M : float
        MP pulley radius, m.
    actuation : callable
        ``actuation(qM1, qI1, qM2, qI2, T_m, T_s) -> (tau_M1, tau_I1, tau_M2, tau_I2, tau_c)``,
        eq. 1 in N m and N (angles rad, tensions N).
    passive : callable
        ``passive(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2) -> (tau_M1, tau_I1, tau_M2, tau_I2)``,
        N m: the spring branch of ``tau_p`` everywhere (no stopper: the simulator
        enforces the stop as a constraint), the MP spring and damping.
    x_t : callable
        ``x_t(qM2, qI2, theta_c) -> float``, the tendon-end displacement of eq. 2, m.
    slider : callable
        ``slider(x_t) -> (x_s, T_s)``: eq. 3-6 for one ``x_t`` (m) -> (m, N).
    has_friction : bool
        The design has a non-zero ``mu_t``, ``F_sl`` or ``tau_f``; only then
        should a simulator call :attr:`actuation_friction` (without friction
        :attr:`actuation` is the model, bit for bit).
    actuation_friction : callable or None
        ``actuation_friction(qM1, qI1, qM2, qI2, dqM1, dqI1, dqM2, dqI2, v_c, T_m, T_s)
        -> (tau_M1, tau_I1, tau_M2, tau_I2, tau_c, a_m, a_s)``: eq. 1 with capstan
        friction whose direction on each piece of the path is ``tanh(u/V_EPS)`` of
        the tendon's speed there, plus joint Coulomb friction
        ``-tau_f*tanh(dq/W_EPS)`` (:func:`tendon_model.symbolic.actuation_friction_dynamic_exprs`);
        ``v_c`` is the belt speed, m/s; ``a_m``, ``a_s`` the belt's tension factors.
        None for a frictionless design.
    F_sl : float
        Slider Coulomb friction, N (the simulator's slider law adds it).
    """

    design: GripperDesign
    x_ofs: float
    r_M: float
    actuation: Callable[..., tuple[float, ...]]
    passive: Callable[..., tuple[float, ...]]
    x_t: Callable[[float, float, float], float]
    slider: Callable[[float], tuple[float, float]]
    has_friction: bool = False
    actuation_friction: Callable[..., tuple[float, ...]] | None = None
    F_sl: float = 0.0


def cache_dir() -> Path:
    """Where the generated model code is kept (see the module notes)."""
    env = os.environ.get("CRAWLERGRIP_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "crawlergrip"


@lru_cache(maxsize=1)
def _source_key() -> str:
    h = hashlib.sha256()
    here = Path(__file__).resolve().parent
    for name in _SOURCES:
        files = sorted((here / name).glob("*.py")) if (here / name).is_dir() else [here / name]
        for f in files:
            h.update(f.relative_to(here).as_posix().encode())
            h.update(f.read_bytes())
    try:
        sympy_version = importlib.metadata.version("sympy")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - sympy is a dependency
        sympy_version = "none"
    h.update(f"sympy {sympy_version}; python {sys.version_info[:2]}".encode())
    return h.hexdigest()[:24]


def _namespace() -> dict[str, object]:
    """What the generated code may name: the ``math`` module's functions and constants."""
    return {k: getattr(math, k) for k in dir(math) if not k.startswith("_")}


def _compile(name: str, source: str) -> types.FunctionType:
    ns = _namespace()
    exec(compile(source, f"<crawlergrip scalar {name}>", "exec"), ns)  # generated by math_template_source
    fn = ns.get("_lambdifygenerated")
    if not isinstance(fn, types.FunctionType):
        raise CrawlergripError(f"generated code of '{name}' defines no function")
    return fn


#: Calls that may be evaluated once per design: the ``math`` functions and ``abs``.
_PURE_CALLS = frozenset(k for k in dir(math) if callable(getattr(math, k)) and not k.startswith("_")) | {
    "abs"
}
#: Names of the ``math`` constants (``pi``, ``e``, ...), known before any call.
_MATH_CONSTANTS = frozenset(k for k in dir(math) if isinstance(getattr(math, k), float))


@dataclass(frozen=True)
class _Template:
    """A compiled template split into its design-only part and the rest (see :func:`_hoist`).

    ``plain`` is the generated function as written; ``body`` the same function with every
    subexpression that depends only on design parameters and constants replaced by a name
    bound at :func:`_bind` time, where ``prelude`` computes those names (in ``names``' order).
    """

    plain: types.FunctionType
    body: types.FunctionType
    prelude: types.FunctionType | None
    names: tuple[str, ...]
    tree: ast.FunctionDef | None = None  # the body's syntax tree (for :func:`step_model`)
    source: str = ""  # the generated source (for :func:`step_model`)


class _Hoister(ast.NodeTransformer):
    """Replace design-only subexpressions of one function by names computed once per design."""

    def __init__(self, fixed: frozenset[str]) -> None:
        self.fixed = set(fixed)  # names whose values are known at bind time
        self.defs: list[tuple[str, ast.expr]] = []

    def is_fixed(self, node: ast.AST) -> bool:
        if isinstance(node, ast.Constant):
            return isinstance(node.value, (int, float))
        if isinstance(node, ast.Name):
            return node.id in self.fixed
        if isinstance(node, ast.BinOp):
            return self.is_fixed(node.left) and self.is_fixed(node.right)
        if isinstance(node, ast.UnaryOp):
            return self.is_fixed(node.operand)
        if isinstance(node, ast.Call):
            return (
                isinstance(node.func, ast.Name)
                and node.func.id in _PURE_CALLS
                and node.func.id not in self.fixed
                and not node.keywords
                and all(self.is_fixed(a) for a in node.args)
            )
        return False

    def _name_for(self, node: ast.expr) -> ast.Name:
        name = f"_k{len(self.defs)}"
        self.defs.append((name, node))
        self.fixed.add(name)
        return ast.Name(id=name, ctx=ast.Load())

    def visit(self, node: ast.AST) -> ast.AST:
        if isinstance(node, (ast.BinOp, ast.UnaryOp, ast.Call)) and self.is_fixed(node):
            if any(isinstance(n, ast.Name) for n in ast.walk(node)):  # not a constant Python folds
                return self._name_for(node)
            return node
        return super().visit(node)

    def visit_FunctionDef(self, node: ast.FunctionDef) -> ast.FunctionDef:
        args = {a.arg for a in node.args.args}
        self.fixed -= args
        body: list[ast.stmt] = []
        for stmt in node.body:
            if (
                isinstance(stmt, ast.Assign)
                and len(stmt.targets) == 1
                and isinstance(stmt.targets[0], ast.Name)
                and self.is_fixed(stmt.value)
            ):
                self.defs.append((stmt.targets[0].id, stmt.value))  # the whole line, once per design
                self.fixed.add(stmt.targets[0].id)
            else:
                body.append(self.visit(stmt))
        node.body = body or [ast.Pass()]
        return node


def _hoist(name: str, source: str) -> _Template:
    """Compile one template twice: as written, and with its design-only arithmetic moved out.

    The moved subexpressions are the same Python operations on the same values,
    evaluated once per design instead of once per call, so the body returns the
    same doubles bit for bit (CPython folds constants and evaluates floats the
    same way in either place); a test checks it over sampled designs and states.
    """
    plain = _compile(name, source)
    hoister = _Hoister(frozenset(_PARAM_NAMES) | _MATH_CONSTANTS)
    tree = hoister.visit(ast.parse(source))
    if not hoister.defs:
        return _Template(plain, plain, None, (), tree.body[0], source)
    names = tuple(n for n, _ in hoister.defs)
    prelude = ast.FunctionDef(
        name="_prelude",
        args=ast.arguments(posonlyargs=[], args=[], kwonlyargs=[], kw_defaults=[], defaults=[]),
        body=[ast.Assign(targets=[ast.Name(id=n, ctx=ast.Store())], value=v) for n, v in hoister.defs]
        + [ast.Return(value=ast.Tuple(elts=[ast.Name(id=n, ctx=ast.Load()) for n in names], ctx=ast.Load()))],
        decorator_list=[],
        returns=None,
        type_params=[],
    )
    tree.body.append(prelude)
    ns = _namespace()
    exec(compile(ast.fix_missing_locations(tree), f"<crawlergrip scalar {name}>", "exec"), ns)
    return _Template(plain, ns["_lambdifygenerated"], ns["_prelude"], names, tree.body[0], source)


def _generate(variant: tuple[bool, bool]) -> dict[str, str]:
    from .scalar_codegen import math_template_source  # sympy: only here

    return {name: math_template_source(name, variant) for name in TEMPLATES}


@lru_cache(maxsize=4)
def _templates(variant: tuple[bool, bool]) -> dict[str, _Template]:
    """The compiled templates of one variant, from the disk cache or generated (and cached)."""
    key = _source_key()
    path = cache_dir() / f"scalar-{int(variant[0])}{int(variant[1])}-{key}.json"
    sources = _cached_sources(path, key)
    if sources is not None:
        try:
            return {name: _hoist(name, src) for name, src in sources.items()}
        except Exception:  # noqa: BLE001 - a damaged entry (any way it is damaged): generate afresh
            pass
    sources = _generate(variant)
    try:
        from .io import atomic_write_text

        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps({"key": key, "variant": list(variant), "templates": sources}))
    except OSError:
        pass  # a read-only home: generate per process, as before
    return {name: _hoist(name, src) for name, src in sources.items()}


def _cached_sources(path: Path, key: str) -> dict[str, str] | None:
    """The template sources of a cache entry, or None when it is missing, stale or damaged.

    An entry is used only when it is a JSON object with this ``key`` and a
    ``templates`` object that maps exactly the names of :data:`TEMPLATES` to
    strings; anything else (a list, a number, a truncated file, bytes that are
    not UTF-8) is regenerated.
    """
    try:
        entry = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(entry, dict) or entry.get("key") != key:
        return None
    templates = entry.get("templates")
    if not isinstance(templates, dict) or set(templates) != set(TEMPLATES):
        return None
    if not all(isinstance(v, str) for v in templates.values()):
        return None
    return templates


def _bind(template: types.FunctionType | _Template, values: Mapping[str, float]) -> types.FunctionType:
    """The template with one design's parameter values (and its design-only terms) bound."""
    if isinstance(template, types.FunctionType):
        return types.FunctionType(template.__code__, {**template.__globals__, **values}, template.__name__)
    body = template.body
    scope = {**body.__globals__, **values}
    if template.prelude is not None:
        try:
            fixed = types.FunctionType(template.prelude.__code__, scope)()
        except (ArithmeticError, ValueError):  # e.g. a zero divisor: keep the error where it was
            return _bind(template.plain, values)
        scope.update(zip(template.names, fixed, strict=True))
    return types.FunctionType(body.__code__, scope, body.__name__)


@lru_cache(maxsize=256)
def scalar_model(design: GripperDesign) -> ScalarModel:
    """Plain Python ``math`` functions of one design for a simulator's step loop (cached per design).

    The code is generated once per model variant from the symbolic source and
    kept on disk (see the module notes); binding a design only attaches its
    parameter values.

    Parameters
    ----------
    design : GripperDesign
        The design; its ``literal_mp_spring`` flag selects the MP spring reading
        (``literal_stopper`` has no effect: the fast path has no stopper branch).

    Returns
    -------
    ScalarModel
        Callables with the design's values bound; see :class:`ScalarModel`.
    """
    if not isinstance(design, GripperDesign):
        raise CrawlergripError(f"scalar_model needs one GripperDesign, got {type(design).__name__}")
    values = {n: float(getattr(design, n)) for n in _PARAM_NAMES}
    t = _templates((bool(design.literal_mp_spring), bool(design.literal_stopper)))
    act, pas, x_t, slider, x_offset = (
        _bind(t[n], values) for n in ("actuation", "passive", "x_t", "slider", "x_offset")
    )
    fric = design.has_friction
    act_f = _bind(t["actuation_friction"], values) if fric else None
    return ScalarModel(design, float(x_offset()), design.r_M, act, pas, x_t, slider, fric, act_f, design.F_sl)


#: The functions a simulator's step loop calls with their design terms as an argument (:func:`step_model`).
STEP_TEMPLATES = ("actuation", "passive", "x_t", "actuation_friction")


@dataclass(frozen=True)
class StepModel:
    """One design's step functions that take its design terms as their last argument.

    ``functions[name](*args, terms[name])`` is :func:`scalar_model`'s function of that
    name at ``*args``, bit for bit: the same generated template with the same design-only
    arithmetic moved out, except that its design terms (the parameters it reads and the
    moved subexpressions) are unpacked from a tuple argument instead of being bound as
    globals. One loop, compiled once (numba, :mod:`planar_sim.jit`) or plain Python, then
    serves every design of a model variant.

    Attributes
    ----------
    design : GripperDesign
    sources : dict of str to str
        Python source of each function (a ``def`` named after its template, ``math``
        names free): the same text for every design of the variant.
    functions : dict of str to function
        The sources compiled in the ``math`` namespace.
    terms : dict of str to tuple of float
        The design's terms of each function, in the order it unpacks them. For a
        frictionless design ``actuation_friction``'s are zeros (it is never called).
    """

    design: GripperDesign
    sources: Mapping[str, str]
    functions: Mapping[str, Callable[..., object]]
    terms: Mapping[str, tuple[float, ...]]


def _step_form(fn: ast.FunctionDef, name: str) -> tuple[str, tuple[str, ...]]:
    """Source of ``fn`` renamed ``name`` with its free names unpacked from a last argument ``_c``."""
    fn = copy.deepcopy(fn)
    args = {a.arg for a in fn.args.args}
    names = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name)}
    stored = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store)}
    free = tuple(sorted(names - args - stored - set(_namespace()) - set(dir(builtins))))
    unpack = ast.Assign(
        targets=[ast.Tuple(elts=[ast.Name(id=n, ctx=ast.Store()) for n in free], ctx=ast.Store())],
        value=ast.Name(id="_c", ctx=ast.Load()),
    )
    fn.name = name
    fn.args.args = [*fn.args.args, ast.arg(arg="_c")]
    fn.body = [unpack, *fn.body]
    return ast.unparse(ast.fix_missing_locations(ast.Module(body=[fn], type_ignores=[]))), free


@lru_cache(maxsize=8)
def _step_parts(variant: tuple[bool, bool], plain: bool) -> dict[str, tuple[str, types.FunctionType, tuple]]:
    """Per step template: source, compiled function and free names (``plain``: not hoisted)."""
    out = {}
    for name, t in _templates(variant).items():
        if name not in STEP_TEMPLATES:
            continue
        tree = ast.parse(t.source).body[0] if plain else t.tree
        source, free = _step_form(tree, name)
        ns = _namespace()
        exec(compile(source, f"<crawlergrip step {name}>", "exec"), ns)  # generated by math_template_source
        out[name] = (source, ns[name], free)
    return out


@lru_cache(maxsize=256)
def step_model(design: GripperDesign) -> StepModel:
    """The step functions of one design with its terms (cached per design); see :class:`StepModel`.

    Parameters
    ----------
    design : GripperDesign
        The design (its ``literal_mp_spring`` flag selects the variant, as in :func:`scalar_model`).

    Returns
    -------
    StepModel
    """
    if not isinstance(design, GripperDesign):
        raise CrawlergripError(f"step_model needs one GripperDesign, got {type(design).__name__}")
    variant = (bool(design.literal_mp_spring), bool(design.literal_stopper))
    values = {n: float(getattr(design, n)) for n in _PARAM_NAMES}
    templates = _templates(variant)
    sources, functions, terms = {}, {}, {}
    for name in STEP_TEMPLATES:
        t = templates[name]
        scope: dict[str, float] | None = dict(values)
        if t.prelude is not None:
            try:
                fixed = types.FunctionType(t.prelude.__code__, {**t.prelude.__globals__, **values})()
                scope.update(zip(t.names, fixed, strict=True))
            except (ArithmeticError, ValueError):  # as _bind: the plain template keeps the error where it was
                scope = None
        unused = name == "actuation_friction" and not design.has_friction
        source, fn, free = _step_parts(variant, scope is None and not unused)[name]
        sources[name], functions[name] = source, fn
        terms[name] = (0.0,) * len(free) if unused else tuple(float((scope or values)[n]) for n in free)
    return StepModel(design, sources, functions, terms)
