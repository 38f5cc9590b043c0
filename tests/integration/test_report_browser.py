"""The design report renders in a real headless browser (Chromium) without any network access.

Skips only when no Chromium binary is installed (Debian: ``apt-get install chromium``).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

from analysis.report import SECTIONS, build_report
from analysis.report.sections import SUMMARY
from tendon_model import GripperDesign

CHROMIUM = next(
    (p for p in (shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome", "chrome")) if p),
    None,
)

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary found"),
]


def _screenshot(url: str, out: Path, width: int = 1280, height: int = 4000) -> None:
    with tempfile.TemporaryDirectory() as profile:
        cmd = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
            f"--screenshot={out}",
            url,
        ]
        subprocess.run(cmd, check=True, timeout=120, capture_output=True, env={**os.environ, "HOME": profile})


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("browser_report")
    return build_report(GripperDesign.paper_optimum(), out, quick=True, label="paper", workers=2)


def test_report_html_is_self_contained(report):
    html = report.html.read_text(encoding="utf-8")
    assert not re.search(r"https?://", html)
    assert "<link" not in html and "<script" not in html and "url(" not in html
    for key, _title, _fn in (SUMMARY, *SECTIONS):
        assert f'id="sec-{key}"' in html


def test_chromium_renders_a_non_blank_page(report, tmp_path):
    from PIL import Image

    shot = tmp_path / "report.png"
    _screenshot(report.html.resolve().as_uri(), shot)
    assert shot.exists() and shot.stat().st_size > 10_000
    img = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    assert img.shape[1] == 1280
    # A blank page is one colour. The report has a dark header band, a light page and
    # coloured plots: demand real contrast and many distinct colours.
    grey = img.mean(axis=2)
    assert grey.std() > 20.0
    assert grey[:60].mean() < 100.0, "the dark title band should be at the top"
    colours = np.unique((img[::4, ::4] // 16).reshape(-1, 3), axis=0)
    assert len(colours) > 50
    # Plots are in the page body: the lower half is not a flat background either.
    body = grey[img.shape[0] // 4 :]
    assert (np.abs(body - np.median(body)) > 40).mean() > 0.01
