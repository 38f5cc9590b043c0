"""The report's conclusions, verdicts and summary come from the same results the figures show, and its
captions give the simulation seed that ``crawlergrip simulate`` reruns."""

from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import pytest

from analysis.report import findings as FD
from analysis.report import sections as S
from analysis.report.document import Section
from analysis.scoring import trial_seeds
from tendon_model import GripperDesign

OBJS = ("box:50x10", "box:50x30", "box:150x10", "box:150x30", "cyl:8", "cyl:20", "cyl:80")
# How the trials end in this fake score: three objects lost, as in issue 14.
ENDS = {
    "box:50x10": ["pinch"] * 4,
    "box:50x30": ["pinch"] * 4,
    "box:150x10": ["pinch", "pinch", "dropped", "pinch"],
    "box:150x30": ["pinch"] * 4,
    "cyl:8": ["dropped"] * 4,
    "cyl:20": ["ejected"] * 4,
    "cyl:80": ["dropped"] * 4,
}


def _tiny_png() -> bytes:
    import io

    from matplotlib.figure import Figure

    buf = io.BytesIO()
    Figure(figsize=(0.2, 0.2)).savefig(buf, format="png")
    return buf.getvalue()


def _fake_score(*_a, seed=0, **_k):
    objs = []
    for i, o in enumerate(OBJS):
        ends = ENDS[o]
        h = [0.3 + 0.01 * j if e in FD.HELD else 0.0 for j, e in enumerate(ends)]
        objs.append(
            SimpleNamespace(
                object=o, lift_heights=h, outcomes=ends, seeds=[trial_seeds(seed, i, j)[0] for j in range(4)]
            )
        )
    return SimpleNamespace(
        objects=objs,
        trials=4,
        valid=True,
        score=2.0,
        mean=0.2,
        minimum=0.0,
        n_invalid=0,
        seed=seed,
        wall_time=1.0,
        protocol={"lift_cap": 3.0},
        versions={},
    )


def _fake_filmstrip(design, obj, seed):
    ends = ENDS[obj]
    return {
        "png": _tiny_png(),
        "seed": seed,
        "lift_height": 0.3 if ends[0] in FD.HELD else 0.0,
        "outcome": ends[0],
        "ended_by": "fell" if ends[0] in FD.HELD else "not_grasped",
        "contacts": ["DP1", "DP2"] if ends[0] in FD.HELD else [],
        "mode_times": {},
    }


def _reach():
    # The paper design's draw-in reach (tendon_model.statics.box_reach, rounded).
    return SimpleNamespace(
        widths=np.array([0.05, 0.05, 0.15, 0.15]),
        thicknesses=np.array([0.01, 0.03, 0.01, 0.03]),
        rise_needed=np.array([0.065, 0.045, 0.063, 0.043]),
        touches=np.array(["PP1", "PP1", "PP2", "PP2"], dtype=object),
        travel=np.array([0.0169, 0.0168, 0.0159, 0.0154]),
        transmittable=np.ones(4, bool),
        balanced=np.array([False, False, True, True]),
        reachable=np.zeros(4, bool),
    )


def _reach_short_dp():
    r = _reach()
    r.rise_needed = r.rise_needed - 0.034
    r.reachable = np.array([False, False, False, True])
    return r


@pytest.fixture()
def built(monkeypatch):
    import analysis.scoring

    monkeypatch.setattr(analysis.scoring, "score_design", _fake_score)
    monkeypatch.setattr(S.trials, "_filmstrip_task", _fake_filmstrip)
    d = GripperDesign.paper_optimum()
    ctx = S.ReportContext(design=d, label="paper", trials=4, seed=0)
    ctx.cache["box_reach"] = _reach()
    ctx.cache["box_reach_alt"] = (_reach_short_dp(), "l_D = 40 mm (Table I lower bound)")
    ctx.cache["grasp_state_map"] = SimpleNamespace(state=np.zeros((3, 3, 2, 2), int))  # all hold
    secs = {}
    trials = next(s for s in S.SECTIONS if s[0] == "trials")
    for key, title, fn in (trials, S.SUMMARY, S.CONCLUSIONS):
        assert key in ("trials", "summary", "conclusions")
        secs[key] = Section(key, title)
        fn(ctx, secs[key])
        assert secs[key].status == "ok", secs[key].notes
    return ctx, secs


def _all_text(sec: Section) -> str:
    parts = list(sec.paragraphs) + list(sec.notes)
    for t in sec.tables:
        parts += [t.caption, *(" ".join(r) for r in t.rows)]
    for f in sec.figures:
        parts += [f.title, f.caption]
    return "\n".join(parts)


def test_conclusions_say_what_is_lost_and_why(built):
    _ctx, secs = built
    text = " ".join(secs["conclusions"].paragraphs)
    assert "holds 3 of 7 objects in every trial, 1 only in some and loses 3" in text
    assert "score (paper eq. 11) 2)" in text
    # cyl:20's ejection is outside the ejection map, said so above the table.
    assert "outside it, so the two results do not contradict each other" in text
    table = secs["conclusions"].tables[0]
    rows = {r[0]: dict(zip(table.columns, r, strict=True)) for r in table.rows}
    assert {o: r["outcomes"] for o, r in rows.items() if r["verdict"] == "lost"} == {
        "cyl:8": "dropped 4",
        "cyl:20": "ejected 4",
        "cyl:80": "dropped 4",
    }
    # What a shorter DP does, from the draw-in reach, is in the table's last column.
    changes = " ".join(r["what to change"] for r in rows.values())
    assert "l_D = 40 mm (Table I lower bound) brings it within reach" in changes
    assert "no parameter found" in changes
    # Why: in the object's filmstrip caption (the per-object section), with the change.
    captions = {f.key: f.caption for f in secs["trials"].figures}
    assert "the crawler gives 15.4 mm" in captions["filmstrip-box-150x30"]
    assert (
        "To change: l_D = 40 mm (Table I lower bound) brings it within reach"
        in captions["filmstrip-box-150x30"]
    )
    assert "finger 1 pushes the box towards finger 2" in captions["filmstrip-box-50x10"]
    # cyl:8 is the tip-radius limit.
    assert "no larger than the fingertip radius (8 mm)" in captions["filmstrip-cyl-8"]
    verdicts = {r[0]: r[1] for r in table.rows}
    assert verdicts == {
        "box:50x10": "grasped",
        "box:50x30": "grasped",
        "box:150x10": "unreliable",
        "box:150x30": "grasped",
        "cyl:8": "lost",
        "cyl:20": "lost",
        "cyl:80": "lost",
    }


_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z'\"])")


def _sentences(paragraphs: list[str]) -> list[str]:
    return [x for p in paragraphs for x in _SENTENCE_END.split(p.strip()) if x]


def test_conclusions_are_three_sentences_then_one_row_per_object(built, tmp_path):
    from analysis.report.document import Report
    from analysis.report.html import render_html
    from analysis.report.pdf import write_pdf

    ctx, secs = built
    sec = secs["conclusions"]
    assert 1 <= len(_sentences(sec.paragraphs)) <= 3, sec.paragraphs
    assert [t.key for t in sec.tables] == ["verdicts"]
    table = sec.tables[0]
    assert table.columns == ["object", "verdict", "mean lift h (mm)", "outcomes", "what to change"]
    score = ctx.cache["score"]
    assert [r[0] for r in table.rows] == [o.object for o in score.objects]
    for row, o in zip(table.rows, score.objects, strict=True):
        n_held = sum(e in FD.HELD for e in o.outcomes)
        want = "grasped" if n_held == len(o.outcomes) else ("lost" if n_held == 0 else "unreliable")
        assert row[1] == want
        h = np.asarray(o.lift_heights, dtype=float)
        assert row[2] == f"{1e3 * h[np.isfinite(h)].mean():.0f}"
        counts = {e: list(o.outcomes).count(e) for e in dict.fromkeys(o.outcomes)}
        assert row[3] == " \u00b7 ".join(f"{k} {v}" for k, v in counts.items())
        v = next(v for v in ctx.cache["findings"].verdicts if v.object == o.object)
        assert row[4] == (v.change.rstrip(".") or ("-" if want == "grasped" else row[4]))
        assert row[4] != "-" or want == "grasped"
    assert table.flags == ["good" if r[1] == "grasped" else "bad" for r in table.rows]
    # Both renderings show the table after the (short) text.
    html = render_html(Report("T", "S", sections=[sec]))
    body = html[html.index('id="sec-conclusions"') :]
    assert body.index("<p>") < body.index("<table")
    assert body.count("<tr") == 1 + len(table.rows)
    for r in table.rows:
        assert f">{r[0]}<" in body
    placed = []
    write_pdf(Report("T", "S", sections=[sec]), tmp_path / "r.pdf", placed=placed)
    assert ("table", "verdicts") in [(k, key) for k, key, _page in placed]


def test_the_conclusions_sentences_stay_three_for_any_findings():
    design = GripperDesign.paper_optimum()
    for ends in (["power"] * 2, ["pinch", "ejected"], ["dropped"] * 2, ["invalid", "power"]):
        score = SimpleNamespace(
            objects=[SimpleNamespace(object="cyl:20", lift_heights=[0.1, 0.0], outcomes=ends, seeds=[1, 2])],
            trials=2,
        )
        for hold in (None, SimpleNamespace(state=np.zeros((2, 2), int))):
            f = FD.build_findings(design, score, state_map=hold)
            paragraphs = FD.conclusions(f, "x", 1.5)
            assert 1 <= len(_sentences(paragraphs)) <= 3, paragraphs


def test_summary_counts_are_the_lift_tables_counts(built):
    _ctx, secs = built
    lift = next(t for t in secs["trials"].tables if t.key == "lift")
    counts: dict[str, int] = {}
    for row in lift.rows:
        for k, v in re.findall(r"(\w+) x(\d+)", row[4]):
            counts[k] = counts.get(k, 0) + int(v)
    summary = {r[0]: r for r in secs["summary"].tables[0].rows}
    want = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
    assert summary["trial outcomes"][1] == want
    assert summary["objects held in every trial / lost in every trial"][1] == "3 of 7 / 3 of 7"
    # The ejection map's 100 % is scoped, and the ejected cylinder is named next to it.
    row = next(r for r in secs["summary"].tables[0].rows if "ejection map" in r[0])
    assert row[1] == "100 %" and "PP + DP" in row[0]
    assert "cyl:20 ejected between the tips" in row[2] and "not tip pinches" in row[2]


def test_captions_give_the_simulation_seed_and_no_trial_s(built):
    ctx, secs = built
    lift = next(t for t in secs["trials"].tables if t.key == "lift")
    strips = [f for f in secs["trials"].figures if f.key.startswith("filmstrip-")]
    assert len(strips) == len(OBJS)
    for i, (o, f, row) in enumerate(zip(OBJS, strips, lift.rows, strict=True)):
        n = trial_seeds(ctx.seed, i, 0)[0]
        assert f"crawlergrip simulate --design paper --object {o} --seed {n}." in f.caption
        assert row[-1] == str(n)
        # The rerun command is the per-object section's (the conclusions table points there).
        assert f"Rerun it with: crawlergrip simulate --design paper --object {o} --seed {n}." in f.caption
    for sec in secs.values():
        assert not re.search(r"[a-z]\(s\)", _all_text(sec))  # "4 trial(s)": a count without its plural


def test_a_filmstrip_that_disagrees_with_the_score_is_said(monkeypatch):
    import analysis.scoring

    def other(design, obj, seed):
        r = _fake_filmstrip(design, obj, seed)
        return {**r, "lift_height": r["lift_height"] + 0.1}

    monkeypatch.setattr(analysis.scoring, "score_design", _fake_score)
    monkeypatch.setattr(S.trials, "_filmstrip_task", other)
    sec = Section("trials", "t")
    S.build_trials(S.ReportContext(design=GripperDesign.paper_optimum(), label="p", trials=4), sec)
    assert any("filmstrip trial of box:50x10" in n for n in sec.notes)


@pytest.mark.slow
def test_the_caption_seed_reruns_the_scored_trial(capsys):
    # Reference: crawlergrip simulate --seed N runs planar_sim.run_trial(design, obj, seed=N); the score's
    # trial j of object i runs with trial_seeds(base, i, j)[0]. Both must give the same trial.
    import json

    from analysis.cli import main
    from analysis.scoring import score_design

    d = GripperDesign.paper_optimum()
    score = score_design(d, objects=["box:150x30"], trials=1, seed=3)
    seed = score.objects[0].seeds[0]
    assert seed == trial_seeds(3, 0, 0)[0] and seed != 3
    command = FD.simulate_command("paper", "box:150x30", seed)
    assert main(command.split()[1:] + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outcome"] == score.objects[0].outcomes[0]
    assert out["lift_height"] == pytest.approx(score.objects[0].lift_heights[0], abs=1e-9)


def test_plural():
    assert FD.plural(1, "trial") == "1 trial" and FD.plural(4, "trial") == "4 trials"
    assert FD.plural(2, "trial was", "trials were") == "2 trials were"
