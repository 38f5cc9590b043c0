"""tendon_model.io: atomic writes leave the old file or the new one, never half; output checks."""

from __future__ import annotations

import json
import os

import pytest

from tendon_model.design import GripperDesign, load_design, save_design
from tendon_model.io import atomic_write, atomic_write_text


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_atomic_write_text_replaces_and_keeps_permissions(tmp_path):
    p = tmp_path / "a.json"
    atomic_write_text(p, "old\n")
    os.chmod(p, 0o640)
    atomic_write_text(p, "new\n")
    assert p.read_text() == "new\n"
    assert p.stat().st_mode & 0o777 == 0o640
    assert _leftovers(tmp_path) == []


def test_failed_write_keeps_old_file_and_leaves_no_temp(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")

    def half(tmp):
        tmp.write_text("half of the ne")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(p, half)
    assert p.read_text() == "old"
    assert _leftovers(tmp_path) == []


def test_missing_folder_is_an_oserror(tmp_path):
    with pytest.raises(OSError):
        atomic_write_text(tmp_path / "nope" / "a.txt", "x")


def test_save_design_uses_the_helper(tmp_path, monkeypatch):
    """save_design goes through atomic_write_text (no fixed ``.tmp`` name that two writers share)."""
    import tendon_model.io as io

    calls = []
    real = io.atomic_write_text
    monkeypatch.setattr(io, "atomic_write_text", lambda path, text: calls.append(path) or real(path, text))
    p = tmp_path / "d.json"
    save_design(GripperDesign.paper_optimum(), p)
    assert calls == [p]
    assert load_design(p) == GripperDesign.paper_optimum()
    assert json.loads(p.read_text())["units"] == "mm"
    assert _leftovers(tmp_path) == []
