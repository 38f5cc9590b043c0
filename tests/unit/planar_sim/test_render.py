"""Pictures of a trial: the filmstrip and the animation are real images, and drawing them leaves
the caller's matplotlib backend alone (a notebook keeps its inline plots)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from planar_sim import TrialProtocol, run_trial
from tendon_model import GripperDesign

# A short trial (no lift) is enough for pictures.
_PROTOCOL = TrialProtocol(lift=False)


@pytest.fixture(scope="module")
def result():
    return run_trial(GripperDesign.paper_optimum(), "box:150x30", _PROTOCOL, seed=0, trace=True)


def test_filmstrip_is_a_picture_of_several_frames(result, tmp_path):
    path = result.filmstrip(tmp_path / "strip.png")
    img = np.asarray(Image.open(path).convert("L"), dtype=float)
    h, w = img.shape
    assert w > 2 * h  # a row of frames
    assert img.std() > 10  # not blank: hand, object and ground drawn on white


def test_animation_has_frames(result, tmp_path):
    path = result.animate(tmp_path / "trial.gif", max_frames=12)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.n_frames > 5


_BACKEND_SCRIPT = """
import sys
import matplotlib
matplotlib.use("svg")  # stands in for a notebook's inline backend
from planar_sim import TrialProtocol, run_trial
from tendon_model import GripperDesign
r = run_trial(GripperDesign.paper_optimum(), "box:150x30", TrialProtocol(lift=False), seed=0, trace=True)
r.filmstrip(sys.argv[1] + "/a.png")
r.animate(sys.argv[1] + "/a.gif", max_frames=4)
print(matplotlib.get_backend())
"""


def test_drawing_keeps_the_callers_backend(tmp_path):
    # A fresh interpreter, so that switching at import time would be seen too.
    out = subprocess.run(
        [sys.executable, "-c", _BACKEND_SCRIPT, str(tmp_path)], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip().lower() == "svg", out.stderr


def test_pictures_need_traces(tmp_path):
    from tendon_model.errors import CrawlergripError

    r = run_trial(GripperDesign.paper_optimum(), "box:150x30", _PROTOCOL, seed=0)
    with pytest.raises(CrawlergripError, match="trace"):
        r.filmstrip(tmp_path / "x.png")
