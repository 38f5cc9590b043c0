"""The one definition of the trial step (planar_sim.step): its argument orders and what it may call."""

from __future__ import annotations

import ast
import builtins
import inspect
import math

import pytest

from planar_sim import step, step_args


def _tuple_assign(target_or_value: str, name: str) -> list[str]:
    """The names of the tuple unpacked from (``value``) or packed into (``target``) ``name`` in loop_steps."""
    fn = ast.parse(inspect.getsource(step.loop_steps)).body[0]
    for node in ast.walk(fn):
        if not (isinstance(node, ast.Assign) and len(node.targets) == 1):
            continue
        target, value = node.targets[0], node.value
        if target_or_value == "value" and isinstance(value, ast.Name) and value.id == name:
            if isinstance(target, ast.Tuple):
                return [e.id for e in target.elts]
        if target_or_value == "target" and isinstance(target, ast.Name) and target.id == name:
            if isinstance(value, ast.Tuple):
                return [e.id for e in value.elts]
    raise AssertionError(f"no tuple assignment of {name}")


def test_the_constants_are_unpacked_in_the_order_they_are_built():
    assert _tuple_assign("value", "c") == list(inspect.signature(step_args.constants).parameters)
    params = [p for p in inspect.signature(step_args.int_constants).parameters if p != "index"]
    assert _tuple_assign("value", "ci") == params + list(step_args.INDICES)


def test_the_state_goes_in_and_out_in_the_order_of_STATE():
    assert _tuple_assign("value", "s") == list(step_args.STATE)
    assert _tuple_assign("target", "s") == list(step_args.STATE)
    assert len(step_args.initial_state(100.0, True, 0.5)) == len(step_args.STATE)


def test_loop_steps_calls_only_what_both_of_its_bindings_provide():
    """Its globals: math, the model's step functions, the engine's operations, the status codes."""
    allowed = {n for n in dir(math) if not n.startswith("_")} | set(dir(builtins))
    allowed |= set(step.MODEL_FUNCTIONS) | set(step.ENGINE_OPS) | {"RUN", "HOLD_END", "BOTTOM", "FELL", "CAP"}
    assert set(step.loop_steps.__code__.co_names) <= allowed
    assert not step.loop_steps.__code__.co_freevars


def test_loop_steps_unbound_says_so():
    sizes = step_args.TUPLE_SIZES
    params = inspect.signature(step_args.constants).parameters
    c = step_args.constants(**{n: (0.0,) * sizes[n] if n in sizes else 1.0 for n in params})
    flags = {n: 1 for n in inspect.signature(step_args.int_constants).parameters if n != "index"}
    ci = step_args.int_constants(**flags, index=dict.fromkeys(step_args.INDICES, 0))
    s = step_args.initial_state(0.0, True, 0.0)
    with pytest.raises(RuntimeError, match="runs bound"):
        step.loop_steps(0, 1, 0, 0, s, [0.0], [0.0], c, ci, None, [], [], [0], [0], (), (), (), ())
