"""Design files from hostile or careless users: one named error per failure, no traceback, no hang."""

from __future__ import annotations

import json
import os

import pytest

from tendon_model.design import GripperDesign, design_from_table, load_design
from tendon_model.errors import CrawlergripError, DesignError, InputFileError
from tendon_model.io import MAX_INPUT_BYTES, read_input_file

TABLE_I_MM = dict(l_D=74, l_P=92, l_M=80, r_I=7, R_I=8, R_M=20, k_s=3.1, T_pt=24)


def _toml(d):
    return "\n".join(f"{k} = {v}" for k, v in d.items())


@pytest.mark.parametrize(
    "name, text, match",
    [
        ("n.toml", "design = 5", "'design' as a table of fields, not a number"),
        ("l.json", json.dumps({"design": [1, 2]}), "not a list"),
        ("s.json", json.dumps({"design": "l_D = 74"}), "not a string"),
        ("z.json", json.dumps({"design": None}), "not null"),
        ("top.json", "null", "must hold a table of design fields, not null"),
        ("num.json", "3.5", "not a number"),
        ("deep.json", "[" * 100_000 + "]" * 100_000, "nested too deeply"),
        ("deep.toml", "a = " + "[" * 100_000 + "]" * 100_000, "nested too deeply"),
        (
            "digits.json",
            json.dumps({**TABLE_I_MM, "l_D": 1}).replace(": 1,", ": " + "9" * 5000 + ",", 1),
            "JSON",
        ),
    ],
)
def test_structure_errors_are_one_input_file_error(tmp_path, name, text, match):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(InputFileError, match=match) as e:
        load_design(p)
    assert str(p) in str(e.value) and "\n" not in str(e.value)
    assert isinstance(e.value, DesignError)  # callers that catch design errors catch it too


def test_not_utf8_is_named(tmp_path):
    p = tmp_path / "b.json"
    p.write_bytes(b"\xff\xfe{}")
    with pytest.raises(InputFileError, match="must be UTF-8 text"):
        load_design(p)


@pytest.mark.parametrize(
    "field, value, words",
    [
        ("k_s", True, "must be a real number, not a boolean"),
        ("l_M", "70", "must be a real number, not a string"),
        ("l_M", None, "must be a real number, not null"),
        ("l_M", [70], "must be a real number, not a list"),
        ("literal_stopper", 1, "must be true or false, not a number"),
    ],
)
def test_only_real_numbers_for_numeric_fields(tmp_path, field, value, words):
    p = tmp_path / "d.json"
    p.write_text(json.dumps({"units": "mm", "design": {**TABLE_I_MM, field: value}}))
    with pytest.raises(DesignError, match=words) as e:
        load_design(p)
    assert str(e.value).startswith(f"{field}=")


def test_booleans_and_strings_in_toml_are_refused(tmp_path):
    p = tmp_path / "d.toml"
    p.write_text(_toml({**TABLE_I_MM, "k_s": "true"}))  # TOML true, not 1 N/mm
    with pytest.raises(DesignError, match="k_s=True .* not a boolean"):
        load_design(p)
    p.write_text(_toml({**TABLE_I_MM, "l_M": '"70"'}))
    with pytest.raises(DesignError, match="l_M='70' .* not a string"):
        load_design(p)


@pytest.mark.parametrize("suffix", [".json", ".toml"])
def test_integer_too_large_for_a_float(tmp_path, suffix):
    p = tmp_path / f"big{suffix}"
    d = {**TABLE_I_MM, "l_D": 10**400}
    p.write_text(json.dumps(d) if suffix == ".json" else _toml(d))
    with pytest.raises(DesignError, match=r"l_D=an integer of about 401 digits .* fits a float") as e:
        load_design(p)
    assert len(str(e.value)) < 200


def test_valid_files_still_load(tmp_path):
    p = tmp_path / "ok.json"
    p.write_text(json.dumps({"units": "mm", "design": {**TABLE_I_MM, "literal_stopper": False}}))
    assert load_design(p) == GripperDesign.from_mm(**TABLE_I_MM)
    assert design_from_table({k: v * 1.0 for k, v in TABLE_I_MM.items()}) == GripperDesign.from_mm(
        **TABLE_I_MM
    )


@pytest.mark.timeout(20)
def test_fifo_named_like_a_design_is_refused_without_blocking(tmp_path):
    p = tmp_path / "x.json"
    os.mkfifo(p)
    with pytest.raises(InputFileError, match="must be a regular file"):
        load_design(p)


@pytest.mark.timeout(20)
def test_device_is_refused_before_reading(tmp_path):
    p = tmp_path / "zero.json"
    p.symlink_to("/dev/zero")
    with pytest.raises(InputFileError, match="must be a regular file"):
        load_design(p)


def test_size_folder_and_suffix_are_checked_before_reading(tmp_path):
    p = tmp_path / "big.json"
    p.write_bytes(b" " * (MAX_INPUT_BYTES + 1))
    with pytest.raises(InputFileError, match=f"at most {MAX_INPUT_BYTES} bytes"):
        load_design(p)
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(InputFileError, match="not a folder"):
        load_design(tmp_path / "dir.toml")
    with pytest.raises(CrawlergripError, match="suffix"):
        read_input_file("/dev/zero", "design file", (".toml", ".json"))
    with pytest.raises(FileNotFoundError, match="design file not found"):
        load_design(tmp_path / "none.json")
