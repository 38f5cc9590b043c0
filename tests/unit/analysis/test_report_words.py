"""The report's trials section speaks the CLI's language: lift heights in mm, stop reasons in words."""

from __future__ import annotations

from types import SimpleNamespace

from analysis.report import sections as S
from analysis.report.document import Section
from tendon_model import GripperDesign


def _tiny_png() -> bytes:
    import io

    from matplotlib.figure import Figure

    buf = io.BytesIO()
    Figure(figsize=(0.2, 0.2)).savefig(buf, format="png")
    return buf.getvalue()


def _fake_score(*_a, **_k):
    objs = [
        SimpleNamespace(object=o, lift_heights=[0.315, 0.105], outcomes=["pinch", "dropped"], seeds=[11, 12])
        for o in ("box:50x10", "cyl:20")
    ]
    return SimpleNamespace(
        objects=objs,
        valid=True,
        score=1.6,
        mean=0.21,
        minimum=0.21,
        n_invalid=0,
        seed=0,
        trials=2,
        wall_time=1.0,
        protocol={"lift_cap": 0.3},
        versions={},
    )


def _fake_filmstrip(design, obj, seed):
    return {
        "png": _tiny_png(),
        "lift_height": 0.0,
        "outcome": "ejected",
        "ended_by": "not_grasped",
        "contacts": [],
        "mode_times": {},
    }


def test_trials_section_in_mm_and_plain_stop_reasons(monkeypatch):
    import analysis.scoring

    monkeypatch.setattr(analysis.scoring, "score_design", _fake_score)
    monkeypatch.setattr(S.trials, "_filmstrip_task", _fake_filmstrip)
    sec = Section("trials", "t")
    S.build_trials(S.ReportContext(design=GripperDesign.paper_optimum(), label="p", trials=2), sec)
    assert sec.status == "ok", sec.notes
    lift = next(t for t in sec.tables if t.key == "lift")
    assert lift.columns[1] == "mean h (mm)" and lift.rows[0][1:4] == ["210", "105", "315"]
    score = dict(next(t for t in sec.tables if t.key == "score").rows)
    assert score["mean lift height (mm)"] == "210"
    caption = next(f for f in sec.figures if f.key.startswith("filmstrip-")).caption
    assert "not_grasped" not in caption and "(not_grasped)" not in caption
    assert "Outcome: ejected, lift 0 mm; the trial stopped because nothing held the object" in caption
