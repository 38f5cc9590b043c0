"""A model cache entry damaged in any shape is regenerated, never a traceback (issue 27, item 6)."""

from __future__ import annotations

import json

import pytest

from tendon_model import scalar
from tendon_model.compiled import DEFAULT_VARIANT, _math_template
from tendon_model.design import GripperDesign

PAPER = GripperDesign.paper_optimum()
STATE = (0.5, 1.0, 0.5, 1.0, 50.0, 20.0)


@pytest.fixture
def entry(tmp_path, monkeypatch):
    monkeypatch.setenv("CRAWLERGRIP_CACHE_DIR", str(tmp_path))
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    scalar.scalar_model(PAPER)
    (path,) = list(tmp_path.glob("scalar-00-*.json"))
    yield path
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()


def _templates_as(value):
    return lambda d: {**d, "templates": value(d["templates"])}


DAMAGE = {
    "templates a list of its names": _templates_as(lambda t: list(t)),
    "templates a number": _templates_as(lambda t: 3),
    "templates null": _templates_as(lambda t: None),
    "a template's code a number": _templates_as(lambda t: {**t, "actuation": 7}),
    "a template's code a list": _templates_as(lambda t: {**t, "passive": ["def f(): pass"]}),
    "a template's code without the function": _templates_as(lambda t: {**t, "actuation": "x = 1\n"}),
    "the entry a list": lambda d: [d],
    "the entry a string": lambda d: "scalar",
}


@pytest.mark.parametrize("damage", list(DAMAGE))
def test_a_damaged_entry_is_regenerated_and_rewritten(entry, damage):
    entry.write_text(json.dumps(DAMAGE[damage](json.loads(entry.read_text()))))
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    values = {n: float(getattr(PAPER, n)) for n in scalar._PARAM_NAMES}
    fresh = scalar._bind(_math_template("actuation", DEFAULT_VARIANT), values)
    assert scalar.scalar_model(PAPER).actuation(*STATE) == fresh(*STATE)
    data = json.loads(entry.read_text())  # written again, whole
    assert isinstance(data["templates"], dict) and set(data["templates"]) == set(scalar.TEMPLATES)


def test_bytes_that_are_not_utf8_are_regenerated(entry):
    entry.write_bytes(b"\xff\xfe\x00garbage")
    scalar._templates.cache_clear()
    scalar.scalar_model.cache_clear()
    scalar.scalar_model(PAPER)
    assert json.loads(entry.read_text())["key"]
