"""Output paths are refused before any work: missing or read-only folders, folders for files, suffixes."""

from __future__ import annotations

import os

import pytest

from analysis.cli._output import check_output_dir, check_output_file
from tendon_model.errors import CrawlergripError


def test_check_output_file(tmp_path, monkeypatch):
    assert check_output_file(tmp_path / "ok.json") == tmp_path / "ok.json"
    with pytest.raises(CrawlergripError, match="--out: folder .*nope does not exist"):
        check_output_file(tmp_path / "nope" / "x.json", "--out")
    with pytest.raises(CrawlergripError, match="is a folder"):
        check_output_file(tmp_path, "--out")
    (tmp_path / "f").write_text("")
    with pytest.raises(CrawlergripError, match="not a folder"):
        check_output_file(tmp_path / "f" / "x.json", "--out")
    # no permission (simulated: the tests may run as root, for whom every folder is writable)
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    with pytest.raises(CrawlergripError, match="not writable"):
        check_output_file(tmp_path / "ok.json", "--out")
    assert not (tmp_path / "ok.json").exists()  # checking creates nothing


def test_check_output_dir(tmp_path):
    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()
    (tmp_path / "file").write_text("")
    with pytest.raises(CrawlergripError, match="is a file, not a folder"):
        check_output_dir(tmp_path / "file", "--out")
    with pytest.raises(CrawlergripError, match="is a file"):
        check_output_dir(tmp_path / "file" / "sub", "--out")


def test_output_suffix_is_checked(tmp_path):
    assert check_output_file(tmp_path / "a.png", "--plot", (".png", ".pdf")) == tmp_path / "a.png"
    with pytest.raises(CrawlergripError, match=r"--plot .*a\.txt: writes .png, .pdf files, not '.txt'"):
        check_output_file(tmp_path / "a.txt", "--plot", (".png", ".pdf"))
    with pytest.raises(CrawlergripError, match="without suffix"):
        check_output_file(tmp_path / "a", "--plot", (".png",))
